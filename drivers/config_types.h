/*
 * Internal to drivers/: how each configuration type (<pa10/config.h>,
 * pa10_config_type_t) is parsed and written. One table, one parse and one
 * format function per type; drivers/config.c never looks at a key's name.
 */
#ifndef PA10_DRIVERS_CONFIG_TYPES_H
#define PA10_DRIVERS_CONFIG_TYPES_H

#include <stdbool.h>
#include <stddef.h>

#include <pa10/config.h>

/** A number as %g writes it in the C locale, for messages (a buffer per use). */
#define PA10_G(d) pa10_num_format((char[32]){0}, 32, 6, (d))

/** Write a message like snprintf (nothing when err is NULL or cap 0). */
void pa10_cfg_msg(char *err, size_t cap, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

typedef struct pa10_cfg_type {
    size_t size; /**< bytes of the field */
    /** Parse text into `out` (size bytes); false with a sentence (no location) in why. */
    bool (*parse)(const pa10_config_key_t *k, const char *text, void *out, char *why, size_t cap);
    /** The value as pa10_config_describe shows it. */
    void (*format)(const pa10_config_key_t *k, const void *field, char *buf, size_t cap);
    /** The value as a URI option (NULL: the type is not one). */
    void (*uri)(const void *field, char *buf, size_t cap);
} pa10_cfg_type_t;

/** The functions of type t (NULL for a type that does not exist). */
const pa10_cfg_type_t *pa10_cfg_type(pa10_config_type_t t);

#endif

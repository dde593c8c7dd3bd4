/*
 * libpa10 transport abstraction.
 *
 * A transport moves PA10 payloads (docs/protocol.md) between the host and
 * the servo driver. Each driver is a const pa10_transport_ops_t with its
 * state in storage inside pa10_t (no malloc). The core only dispatches
 * through the table; drivers/ holds every implementation and the URI
 * registry (pa10_open in <pa10/pa10.h>).
 *
 * Time is in nanoseconds on the transport's clock (CLOCK_MONOTONIC for real
 * links, simulated time for `sim:`).
 */
#ifndef PA10_TRANSPORT_H
#define PA10_TRANSPORT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <pa10/error.h>
#include <pa10/export.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Bytes of transport state inside pa10_t: the driver's state lives there
 * (pa10_transport_storage), aligned for any type (PA10_TRANSPORT_ALIGN in
 * <pa10/pa10.h>). The default, 16 KiB, holds every built-in driver, the
 * simulator and a fault: wrapper around it included.
 *
 * A bare-metal build sets it to what its own transport's state needs,
 * with the same -DPA10_TRANSPORT_STORAGE=N for the library and for every
 * file that includes <pa10/pa10.h>: it changes sizeof(pa10_t), and
 * pa10_open / pa10_attach refuse a caller built with another value
 * (PA10_EABI). The smallest useful value is the size of that state (16
 * bytes leave room for a pointer to state kept elsewhere); a driver
 * refuses storage too small for it at open. pa10_handle_size() tells a
 * program the size the library was built with.
 */
#ifndef PA10_TRANSPORT_STORAGE
#define PA10_TRANSPORT_STORAGE 16384
#endif

/**
 * A clock: `now` returns nanoseconds on a monotonic time base;
 * `sleep_until` blocks until the absolute time `t` (returns 0 or a
 * negative pa10_err). A simulated clock advances instead of sleeping.
 */
typedef struct pa10_clock {
    uint64_t (*now)(void *ctx);
    int (*sleep_until)(void *ctx, uint64_t t);
    void *ctx;
} pa10_clock_t;

/** What a link can carry. */
typedef struct pa10_link_props {
    double bit_rate;         /**< bit/s on the medium, 0 if not meaningful */
    uint32_t bits_per_cycle; /**< worst-case bits of one C command + C reply exchange */
    double max_rate;         /**< Hz the link sustains in lock step; 0 = no limit known */
    bool virtual_time;       /**< the transport's clock is simulated */
} pa10_link_props_t;

/**
 * The ops table of one driver. Every function receives the driver's state
 * pointer (inside pa10_t). Unless stated, functions return 0 or a negative
 * pa10_err, and PA10_EIO leaves the errno in `os_error`.
 */
typedef struct pa10_transport_ops {
    const char *name; /**< scheme, e.g. "udp" */

    /** Send one payload. Must not block longer than a cycle. */
    int (*send)(void *st, const uint8_t *buf, size_t len);

    /**
     * Receive one payload, waiting until the absolute `deadline` at most.
     * Returns its length (> 0), PA10_ETIMEDOUT when nothing arrived,
     * PA10_EPROTO when one malformed frame was consumed (bad CRC, framing;
     * the caller counts it and may call again), PA10_ENOSPC (frame dropped),
     * PA10_ECLOSED, or PA10_EIO.
     */
    int (*recv)(void *st, uint8_t *buf, size_t cap, uint64_t deadline);

    /** Close the link, restore what open changed. Never fails. */
    void (*close)(void *st);

    /** A file descriptor to poll for readability, or -1 (optional: NULL = none). */
    int (*poll_fd)(const void *st);

    /** Link properties (optional: NULL = unknown, no rate limit). */
    int (*props)(const void *st, pa10_link_props_t *props);

    /** The driver's own clock, if it has one (optional: NULL = host monotonic clock). */
    int (*clock)(void *st, pa10_clock_t *clock);

    /** The last OS error (errno) of the driver, 0 if none (optional). */
    int (*os_error)(const void *st);

    /**
     * Re-open a link that `close` closed, with the same settings and, for a
     * simulator, the same simulated arm (optional: without it, reset after
     * end returns PA10_ENOTSUP).
     */
    int (*reopen)(void *st);
} pa10_transport_ops_t;

#ifdef __cplusplus
}
#endif

#endif

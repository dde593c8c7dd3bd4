/*
 * libpa10 configuration files (docs/configuration.md).
 *
 * One INI format (parsed with inih) for the settings an installation
 * needs: device, cycle rate, standby posture, speeds (only ever lower than
 * the built-in table), arm variant, encoder offsets, dwell times, the
 * supervision tolerances, the simulator's parameters, the session's.
 *
 * Sources, later over earlier: the defaults; the system file
 * (PA10_CONFIG_SYSTEM, /etc/pa10/pa10.conf); the user's file
 * ($XDG_CONFIG_HOME/pa10/pa10.conf, or ~/.config/pa10/pa10.conf); files
 * loaded explicitly (pa10ctl --config FILE); an environment variable
 * (PA10_DEVICE, set as PA10_CONFIG_ENVIRONMENT); single settings such as
 * command-line options (pa10_config_set). Every value remembers where it
 * came from. The options of the udp: and serial: transports come from
 * their sections through pa10_config_device, pa10-sim's from [pa10-sim]
 * and [sim].
 *
 * Errors name the file and line: unknown sections or keys, a key given
 * twice in one file, values that do not parse or are out of range, a speed
 * or acceleration above the built-in table. A failed load leaves the
 * configuration as it was.
 *
 * Allocation-free (the structure is caller-owned). Not thread-safe on one
 * structure.
 */
#ifndef PA10_CONFIG_H
#define PA10_CONFIG_H

#include <stdbool.h>
#include <stddef.h>

#include <pa10/export.h>
#include <pa10/pa10.h>
#include <pa10/sim.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PA10_CONFIG_SYSTEM "/etc/pa10/pa10.conf"
#define PA10_CONFIG_PATH_MAX 256
#define PA10_CONFIG_FILES_MAX 8

/** Where a value came from. */
typedef enum pa10_config_source {
    PA10_CONFIG_DEFAULT = 0,
    PA10_CONFIG_FILE,
    PA10_CONFIG_COMMAND_LINE,
    /** An environment variable (pa10ctl's PA10_DEVICE): over every file,
     *  under the command line (a file read later keeps it, and a setting
     *  from this source does not replace one from the command line). */
    PA10_CONFIG_ENVIRONMENT
} pa10_config_source_t;

typedef struct pa10_config_origin {
    pa10_config_source_t source;
    unsigned char file; /**< index into files[] for PA10_CONFIG_FILE */
    unsigned line;      /**< line in that file */
} pa10_config_origin_t;

/** The settings, as parsed (units as docs/configuration.md gives them). */
typedef struct pa10_config_values {
    char device[PA10_CONFIG_PATH_MAX];
    double rate;
    int variant; /* 7 or 6 */
    double standby[PA10_AXES];
    double init_speed, setpoint_timeout, reply_deadline;
    double missed_replies;
    double brake_dwell, servo_on_dwell, servo_off_dwell;
    double hold_gain, hold_speed, speed_scale;
    double servo_off_word, trailer_word, axis_base;
    double max_speed[PA10_AXES], max_accel[PA10_AXES], offset[PA10_AXES], sign[PA10_AXES];
    int sim_params; /* 0 default, 1 worst */
    double sim_watchdog, sim_lag, sim_brake_engage_delay, sim_brake_release_delay;
    double sim_extended_reply, sim_axis_base;
    char runtime_dir[PA10_CONFIG_PATH_MAX];
    char trace[PA10_CONFIG_PATH_MAX];
    /* [udp] and [serial]: options of those transports (pa10_config_device) */
    double udp_timeout, udp_max_rate;
    double serial_baud, serial_timeout, serial_low_latency;
    /* [pa10-sim]: the daemon's own settings */
    char pa10sim_listen[PA10_CONFIG_PATH_MAX];
    char pa10sim_ready_file[PA10_CONFIG_PATH_MAX];
    char pa10sim_state_file[PA10_CONFIG_PATH_MAX];
    char pa10sim_fault[PA10_CONFIG_PATH_MAX];
    double pa10sim_priority, pa10sim_duration, pa10sim_quiet;
    /* [session]: SCHED_FIFO priority of a pa10ctl session (0: normal) */
    double session_priority;
    /* [modbus]: pa10ctl's Modbus gateway (docs/modbus.md); "" listens nowhere */
    char modbus_listen[PA10_CONFIG_PATH_MAX];
    double modbus_motion, modbus_unit;
} pa10_config_values_t;

/** Room in the origin table (at least the number of keys). */
#define PA10_CONFIG_KEYS 96

/** A configuration: values, their origins and the files read. */
typedef struct pa10_config {
    pa10_config_values_t v;
    pa10_config_origin_t origin[PA10_CONFIG_KEYS];
    bool set[PA10_CONFIG_KEYS]; /**< given by a file or the command line */
    char files[PA10_CONFIG_FILES_MAX][PA10_CONFIG_PATH_MAX];
    unsigned nfiles;
} pa10_config_t;

/** Defaults for every key. Returns 0 or PA10_EINVAL. */
PA10_API int pa10_config_init(pa10_config_t *c);

/**
 * Read one file on top of what is there. Returns 0, PA10_EIO (cannot be
 * read; the message in err names the OS error) or PA10_ECONFIG with a
 * message "FILE:LINE: ..." in err (cap bytes).
 */
PA10_API int pa10_config_load(pa10_config_t *c, const char *path, char *err, size_t cap);

/**
 * Read the system file and then the user's file, each only if it exists.
 * Returns 0 or the first error of pa10_config_load.
 */
PA10_API int pa10_config_load_default(pa10_config_t *c, char *err, size_t cap);

/**
 * Set one key ("section.key", e.g. "arm.rate", "S1.max_speed",
 * "sim.watchdog") from a string, as coming from `source` (normally
 * PA10_CONFIG_COMMAND_LINE). A value from PA10_CONFIG_ENVIRONMENT is
 * checked but does not replace one from the command line. Returns 0 or
 * PA10_ECONFIG with a message.
 */
PA10_API int pa10_config_set(pa10_config_t *c, const char *key, const char *value,
                             pa10_config_source_t source, char *err, size_t cap);

/**
 * Options for pa10_open_opts from the configuration: defaults, then the
 * variant's joint table lowered per axis and by speed_scale, offsets and
 * signs, timings, the simulator's parameters. Returns 0 or PA10_ECONFIG
 * with a message (e.g. a standby posture outside the software limits).
 */
PA10_API int pa10_config_options(const pa10_config_t *c, pa10_options_t *o, char *err,
                                 size_t cap);

/**
 * The device URI to open: arm.device with the keys of the matching
 * transport section that a file, the environment or the command line set
 * ([udp] timeout, max_rate for udp://; [serial] baud, timeout, low_latency
 * for serial:) appended as URI options, "?key=value&...", except those the
 * URI already gives (an option written in the URI wins over the file). A
 * fault: URI gets them on its inner URI (before the last '#'); sim: and
 * other schemes are returned unchanged ([sim] goes through
 * pa10_config_options). Durations are written in seconds. Writes at most
 * cap bytes (a URI is at most 255 characters). Returns 0, PA10_EINVAL, or
 * PA10_ECONFIG with a message in err (e.g. the URI would be too long).
 * The buffers are the caller's. Reads only the configuration: no I/O, no
 * allocation, never blocks; may run concurrently with other readers.
 */
PA10_API int pa10_config_device(const pa10_config_t *c, char *uri, size_t cap, char *err,
                                size_t errcap);

/**
 * The simulator's parameters from the configuration: arm.variant's
 * default set, or the worst plausible one (sim.params), then every [sim]
 * key that was set (pa10-sim uses it; pa10_config_options puts the same
 * into o->sim_params). Returns 0 or PA10_EINVAL. Writes only *p (the
 * caller's); never blocks; may run concurrently with other readers.
 */
PA10_API int pa10_config_sim_params(const pa10_config_t *c, pa10_sim_params_t *p);

/** Number of keys (for listing). */
PA10_API unsigned pa10_config_key_count(void);

/**
 * Describe key i (0..count-1) into caller buffers: its "section.key" name,
 * its value as text and where it came from ("default", "FILE:LINE",
 * "command line", "environment"). Returns 0 or PA10_EINVAL.
 */
PA10_API int pa10_config_describe(const pa10_config_t *c, unsigned i, char *name, size_t ncap,
                                  char *value, size_t vcap, char *origin, size_t ocap);

#ifdef __cplusplus
}
#endif

#endif

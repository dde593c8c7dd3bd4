/*
 * libpa10 configuration files: INI, parsed by inih, every key in one table
 * (docs/configuration.md lists them). See <pa10/config.h>.
 */
#include <ctype.h>
#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include <pa10/config.h>

#include "internal.h"

enum type {
    T_STRING,  /* text up to PA10_CONFIG_PATH_MAX - 1 */
    T_NUMBER,  /* finite double in [min, max] */
    T_INTEGER, /* whole number in [min, max] (decimal or 0x hex) */
    T_BOOL,    /* 0/1, true/false, yes/no, on/off */
    T_VARIANT, /* 7c or 6c */
    T_PARAMS,  /* default or worst */
    T_VECTOR,  /* seven comma-separated numbers, each in [min, max] */
    T_SERVO_OFF, /* a command word with the brake bit and without the servo bit */
    T_AXIS_SPEED, /* > 0 and at most the built-in table's speed of the axis */
    T_AXIS_ACCEL, /* > 0 and at most the built-in table's acceleration of the axis */
    T_SIGN,    /* 1 or -1 */
    T_BAUD,    /* one of the serial line rates of docs/transports.md */
    T_LISTEN   /* pa10-sim's udp://HOST:PORT, pty or serial:pty */
};


typedef struct key {
    const char *section;
    const char *name;
    enum type type;
    double min, max;
    size_t off;
    int axis;
    const char *unit;
} cfg_key_t;

#define V(field) offsetof(pa10_config_values_t, field)
#define AXIS(sec, i)                                                                  \
    {sec, "max_speed", T_AXIS_SPEED, 0, 0, V(max_speed[i]), i, "rad/s"},             \
    {sec, "max_accel", T_AXIS_ACCEL, 0, 0, V(max_accel[i]), i, "rad/s^2"},           \
    {sec, "offset", T_NUMBER, -3.141592653589793, 3.141592653589793, V(offset[i]), i, "rad"}, \
    {sec, "sign", T_SIGN, -1, 1, V(sign[i]), i, ""}

static const cfg_key_t keys[] = {
    {"arm", "device", T_STRING, 0, 0, V(device), -1, "URI"},
    {"arm", "rate", T_NUMBER, 1, 20000, V(rate), -1, "Hz"},
    {"arm", "variant", T_VARIANT, 0, 0, V(variant), -1, ""},
    {"arm", "standby", T_VECTOR, -4.72, 4.72, V(standby), -1, "rad"},
    {"arm", "init_speed", T_NUMBER, 0.01, 1, V(init_speed), -1, "fraction"},
    {"arm", "setpoint_timeout", T_NUMBER, 0.002, 60, V(setpoint_timeout), -1, "s"},
    {"arm", "reply_deadline", T_NUMBER, 0.05, 1, V(reply_deadline), -1, "fraction"},
    {"arm", "missed_replies", T_INTEGER, 1, 100, V(missed_replies), -1, "replies"},
    {"arm", "brake_dwell", T_NUMBER, 0, 10, V(brake_dwell), -1, "s"},
    {"arm", "servo_on_dwell", T_NUMBER, 0, 10, V(servo_on_dwell), -1, "s"},
    {"arm", "servo_off_dwell", T_NUMBER, 0, 10, V(servo_off_dwell), -1, "s"},
    {"arm", "hold_gain", T_NUMBER, 0.1, 100, V(hold_gain), -1, "1/s"},
    {"arm", "hold_speed", T_NUMBER, 0.001, 1, V(hold_speed), -1, "fraction"},
    {"arm", "speed_scale", T_NUMBER, 0.001, 1, V(speed_scale), -1, "fraction"},
    {"arm", "servo_off_word", T_SERVO_OFF, 0, 0xFFFF, V(servo_off_word), -1, "word"},
    {"arm", "trailer_word", T_INTEGER, 0, 0xFFFF, V(trailer_word), -1, "word"},
    {"arm", "axis_base", T_INTEGER, 0, 1, V(axis_base), -1, ""},
    AXIS("S1", 0), AXIS("S2", 1), AXIS("S3", 2), AXIS("E1", 3),
    AXIS("E2", 4), AXIS("W1", 5), AXIS("W2", 6),
    {"sim", "params", T_PARAMS, 0, 0, V(sim_params), -1, ""},
    {"sim", "watchdog", T_NUMBER, 0.001, 10, V(sim_watchdog), -1, "s"},
    {"sim", "lag", T_NUMBER, 0, 1, V(sim_lag), -1, "s"},
    {"sim", "brake_engage_delay", T_NUMBER, 0, 1, V(sim_brake_engage_delay), -1, "s"},
    {"sim", "brake_release_delay", T_NUMBER, 0, 1, V(sim_brake_release_delay), -1, "s"},
    {"sim", "extended_reply", T_BOOL, 0, 1, V(sim_extended_reply), -1, ""},
    {"sim", "axis_base", T_INTEGER, 0, 1, V(sim_axis_base), -1, ""},
    {"session", "runtime_dir", T_STRING, 0, 0, V(runtime_dir), -1, "path"},
    {"session", "trace", T_STRING, 0, 0, V(trace), -1, "path"},
    {"session", "priority", T_INTEGER, 0, 99, V(session_priority), -1, ""},
    {"modbus", "listen", T_STRING, 0, 0, V(modbus_listen), -1, "URI"}, /* docs/modbus.md */
    {"modbus", "motion", T_BOOL, 0, 1, V(modbus_motion), -1, ""},
    {"modbus", "unit", T_INTEGER, 1, 247, V(modbus_unit), -1, ""},
    {"udp", "timeout", T_NUMBER, 0, 10, V(udp_timeout), -1, "s"},
    {"udp", "max_rate", T_NUMBER, 0, 1e6, V(udp_max_rate), -1, "Hz"},
    {"serial", "baud", T_BAUD, 9600, 4000000, V(serial_baud), -1, "baud"},
    {"serial", "timeout", T_NUMBER, 0, 10, V(serial_timeout), -1, "s"},
    {"serial", "low_latency", T_BOOL, 0, 1, V(serial_low_latency), -1, ""},
    {"pa10-sim", "listen", T_LISTEN, 0, 0, V(pa10sim_listen), -1, "URI"},
    {"pa10-sim", "ready_file", T_STRING, 0, 0, V(pa10sim_ready_file), -1, "path"},
    {"pa10-sim", "state_file", T_STRING, 0, 0, V(pa10sim_state_file), -1, "path"},
    {"pa10-sim", "fault", T_STRING, 0, 0, V(pa10sim_fault), -1, ""},
    {"pa10-sim", "priority", T_INTEGER, 0, 99, V(pa10sim_priority), -1, ""},
    {"pa10-sim", "duration", T_NUMBER, 0, 1e6, V(pa10sim_duration), -1, "s"},
    {"pa10-sim", "quiet", T_BOOL, 0, 1, V(pa10sim_quiet), -1, ""},
};

/* Keys whose value is text (the others are doubles, or the int variant/params). */
static bool is_text(const cfg_key_t *k)
{
    return k->type == T_STRING || k->type == T_LISTEN;
}

#define NKEYS (sizeof keys / sizeof keys[0])
_Static_assert(NKEYS <= PA10_CONFIG_KEYS, "the origin table must hold every key");

static void msg(char *err, size_t cap, const char *fmt, ...)
{
    if (!err || !cap)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, cap, fmt, ap);
    va_end(ap);
}

static double *num(pa10_config_values_t *v, const cfg_key_t *k)
{
    return (double *)(void *)((char *)v + k->off);
}

static char *str(pa10_config_values_t *v, const cfg_key_t *k)
{
    return (char *)v + k->off;
}

static const void *field(const pa10_config_values_t *v, const cfg_key_t *k)
{
    return (const char *)v + k->off;
}

unsigned pa10_config_key_count(void)
{
    return (unsigned)NKEYS;
}

int pa10_config_init(pa10_config_t *c)
{
    if (!c)
        return PA10_EINVAL;
    memset(c, 0, sizeof *c);
    pa10_options_t o;
    pa10_options_default(&o);
    pa10_sim_params_t sp;
    pa10_sim_params_default(&sp, PA10_VARIANT_7C);
    pa10_config_values_t *v = &c->v;
    strcpy(v->device, "sim:");
    v->rate = o.rate;
    v->variant = 7;
    v->init_speed = o.init_speed;
    v->setpoint_timeout = o.setpoint_timeout;
    v->reply_deadline = o.reply_deadline;
    v->missed_replies = o.missed_replies;
    v->brake_dwell = o.brake_dwell;
    v->servo_on_dwell = o.servo_on_dwell;
    v->servo_off_dwell = o.servo_off_dwell;
    v->hold_gain = o.hold_gain;
    v->hold_speed = o.hold_speed;
    v->speed_scale = 1.0;
    v->servo_off_word = o.servo_off_word;
    v->trailer_word = o.trailer_word;
    v->axis_base = o.axis_base;
    for (int i = 0; i < PA10_AXES; i++) {
        v->max_speed[i] = o.joints.joint[i].max_speed;
        v->max_accel[i] = o.joints.joint[i].max_accel;
        v->sign[i] = 1;
    }
    v->sim_watchdog = sp.watchdog;
    v->sim_lag = sp.lag[0];
    v->sim_brake_engage_delay = sp.brake_engage_delay;
    v->sim_brake_release_delay = sp.brake_release_delay;
    v->sim_axis_base = sp.axis_base;
    v->session_priority = 20;
    v->modbus_unit = 1;
    v->serial_baud = 3000000;
    v->serial_low_latency = 1;
    strcpy(v->pa10sim_listen, "udp://127.0.0.1:7010");
    return PA10_OK;
}

static const cfg_key_t *find_key(const char *section, const char *name, unsigned *index)
{
    for (unsigned i = 0; i < NKEYS; i++) {
        if (!strcasecmp(keys[i].section, section) && !strcmp(keys[i].name, name)) {
            *index = i;
            return &keys[i];
        }
    }
    return NULL;
}

static bool known_section(const char *section)
{
    for (unsigned i = 0; i < NKEYS; i++)
        if (!strcasecmp(keys[i].section, section))
            return true;
    return false;
}

/* Parse one number strictly; false if it is not a finite number. */
static bool parse_number(const char *s, double *out, const char **end)
{
    char *e;
    errno = 0;
    double d = strtod(s, &e);
    if (e == s || errno == ERANGE || !isfinite(d))
        return false;
    *out = d;
    *end = e;
    return true;
}

/* A whole number in decimal (a leading zero is not octal); `hex` also takes 0x. */
static bool parse_whole(const char *s, bool hex, double *out)
{
    if (!*s || *s == '+')
        return false;
    const char *digits = *s == '-' ? s + 1 : s;
    int base = 10;
    if (digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
        if (!hex)
            return false;
        base = 16;
        digits += 2;
    }
    /* strtol would skip spaces and a second sign, and take "0x" as 0. */
    if (!(base == 16 ? isxdigit((unsigned char)*digits) : isdigit((unsigned char)*digits)))
        return false;
    char *e;
    errno = 0;
    long l = strtol(s, &e, base);
    if (*e || errno == ERANGE)
        return false;
    *out = (double)l;
    return true;
}

/* Parse `value` for key k into v; on error write what is wrong (no location) into why. */
static bool parse_value(const cfg_key_t *k, const char *value, pa10_config_values_t *v, char *why,
                        size_t cap)
{
    pa10_joint_table_t builtin;
    pa10_joints_default(&builtin, PA10_VARIANT_7C);
    double d;
    const char *end;
    switch (k->type) {
    case T_STRING:
    case T_LISTEN:
        if (!*value || strlen(value) >= PA10_CONFIG_PATH_MAX) {
            msg(why, cap, "must be 1 to %d characters", PA10_CONFIG_PATH_MAX - 1);
            return false;
        }
        if (k->type == T_LISTEN && strcmp(value, "pty") && strcmp(value, "serial:pty") &&
            (strncmp(value, "udp://", 6) || !strchr(value + 6, ':') || value[6] == ':')) {
            msg(why, cap, "must be udp://HOST:PORT, pty or serial:pty");
            return false;
        }
        strcpy(str(v, k), value);
        return true;
    case T_BAUD:
        if (!parse_whole(value, false, &d)) {
            msg(why, cap, "must be a whole number");
            return false;
        }
        if (d > 0 && d <= 4e9 && pa10_serial_baud_supported((unsigned long)d)) {
            *num(v, k) = d;
            return true;
        }
        msg(why, cap, "%g is not a line rate serial: supports (docs/transports.md lists them)", d);
        return false;
    case T_VARIANT:
        if (!strcasecmp(value, "7c") || !strcasecmp(value, "6c")) {
            *(int *)(void *)((char *)v + k->off) = value[0] - '0';
            return true;
        }
        msg(why, cap, "must be 7c or 6c");
        return false;
    case T_PARAMS:
        if (!strcmp(value, "default") || !strcmp(value, "worst")) {
            *(int *)(void *)((char *)v + k->off) = value[0] == 'w';
            return true;
        }
        msg(why, cap, "must be default or worst");
        return false;
    case T_BOOL: {
        static const char *const yes[] = {"1", "true", "yes", "on"};
        static const char *const no[] = {"0", "false", "no", "off"};
        for (int i = 0; i < 4; i++) {
            if (!strcasecmp(value, yes[i]) || !strcasecmp(value, no[i])) {
                *num(v, k) = !strcasecmp(value, yes[i]);
                return true;
            }
        }
        msg(why, cap, "must be a boolean (1/0, true/false, yes/no, on/off)");
        return false;
    }
    case T_VECTOR: {
        double vec[PA10_AXES];
        const char *p = value;
        for (int i = 0; i < PA10_AXES; i++) {
            while (*p == ' ' || *p == '\t')
                p++;
            if (!parse_number(p, &vec[i], &end)) {
                msg(why, cap, "must be seven comma-separated numbers");
                return false;
            }
            if (vec[i] < k->min || vec[i] > k->max) {
                msg(why, cap, "value %d (%g) out of range [%g, %g] %s", i + 1, vec[i], k->min,
                    k->max, k->unit);
                return false;
            }
            p = end;
            while (*p == ' ' || *p == '\t')
                p++;
            if (i < PA10_AXES - 1 && *p++ != ',') {
                msg(why, cap, "must be seven comma-separated numbers");
                return false;
            }
        }
        if (*p) {
            msg(why, cap, "must be seven comma-separated numbers");
            return false;
        }
        memcpy(num(v, k), vec, sizeof vec);
        return true;
    }
    case T_INTEGER:
    case T_SERVO_OFF:
    case T_SIGN:
        if (!parse_whole(value, k->type == T_SERVO_OFF || !strcmp(k->name, "trailer_word"),
                         &d)) {
            msg(why, cap, "must be a whole number");
            return false;
        }
        if (k->type == T_SIGN && d != 1 && d != -1) {
            msg(why, cap, "must be 1 or -1");
            return false;
        }
        if (d < k->min || d > k->max) {
            msg(why, cap, "out of range [%g, %g]", k->min, k->max);
            return false;
        }
        if (k->type == T_SERVO_OFF &&
            (((unsigned)d & PA10_CW_SERVO) || !((unsigned)d & PA10_CW_BRAKE))) {
            msg(why, cap, "must set the brake bit (0x0001) and clear the servo bit (0x0002)");
            return false;
        }
        *num(v, k) = d;
        return true;
    case T_NUMBER:
    case T_AXIS_SPEED:
    case T_AXIS_ACCEL:
        if (!parse_number(value, &d, &end) || *end) {
            msg(why, cap, "must be a number");
            return false;
        }
        if (k->type == T_NUMBER && (d < k->min || d > k->max)) {
            msg(why, cap, "%g out of range [%g, %g] %s", d, k->min, k->max, k->unit);
            return false;
        }
        if (k->type != T_NUMBER) {
            const pa10_joint_t *j = &builtin.joint[k->axis];
            double top = k->type == T_AXIS_SPEED ? j->max_speed : j->max_accel;
            if (!(d > 0.0)) {
                msg(why, cap, "must be above 0");
                return false;
            }
            if (d > top) {
                msg(why, cap, "%g is above the built-in %s of %s (%g %s): a configuration may only lower it",
                    d, k->type == T_AXIS_SPEED ? "maximum speed" : "maximum acceleration",
                    j->name, top, k->unit);
                return false;
            }
        }
        *num(v, k) = d;
        return true;
    }
    return false;
}

/* ---- files ---------------------------------------------------------------- */

typedef struct load {
    pa10_config_t *c;
    const char *path;
    unsigned char file;
    FILE *f;
    unsigned line;
    bool seen[NKEYS];
    char *err;
    size_t cap;
    bool failed;
    unsigned fail_line; /* line of the first error found by the reader or handler */
    unsigned last_key;  /* 1 + index of the last key read since the last [section], or 0 */
    bool indented;      /* the line being parsed starts with white space */
    int read_errno;     /* the file could not be read (0: it could) */
} load_t;

/* Record the first error of a load as "FILE:LINE: what" (later ones are dropped). */
static void fail(load_t *l, unsigned line, const char *fmt, ...)
{
    if (l->failed)
        return;
    l->failed = true;
    l->fail_line = line;
    char what[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    msg(l->err, l->cap, "%s:%u: %s", l->path, line, what);
}

/*
 * Check a [section] line as inih will read it: the name runs from '[' to
 * ']' (a ';' after a space starts a comment first, a syntax error for inih).
 * inih calls the handler only for keys, so an unknown section with no key
 * in it would otherwise pass unnoticed. An indented line after a key is not
 * a section for inih but the continuation of that key's value (the handler
 * refuses it).
 */
static void section_line(load_t *l, const char *raw)
{
    const char *p = raw;
    while (*p && isspace((unsigned char)*p))
        p++;
    if (*p != '[' || (p > raw && l->last_key))
        return;
    const char *end = p + 1;
    while (*end && *end != ']' && !(*end == ';' && isspace((unsigned char)end[-1])))
        end++;
    if (*end != ']')
        return; /* inih's syntax error */
    char name[16];
    size_t n = (size_t)(end - (p + 1));
    if (n >= sizeof name) {
        fail(l, l->line, "unknown section [%.*s]", (int)n, p + 1);
        return;
    }
    memcpy(name, p + 1, n);
    name[n] = '\0';
    if (!known_section(name))
        fail(l, l->line, "unknown section [%s]", name);
    l->last_key = 0;
}

/*
 * inih reader: fgets that counts lines, so handler errors can name the
 * line. A line that does not fit inih's buffer is an error on that line
 * (inih would read the rest of it as further lines).
 */
static char *reader(char *s, int n, void *stream)
{
    load_t *l = stream;
    char *r = fgets(s, n, l->f);
    if (r) {
        l->line++;
        size_t len = strlen(r);
        if (len == (size_t)n - 1 && r[len - 1] != '\n' && !feof(l->f))
            fail(l, l->line, "line longer than %d characters", INI_MAX_LINE - 2);
        l->indented = *r != '\n' && isspace((unsigned char)*r);
        section_line(l, r);
    } else if (ferror(l->f)) {
        l->read_errno = errno ? errno : EIO; /* e.g. EISDIR: fopen takes a directory */
    }
    return r;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    load_t *l = user;
    if (l->failed)
        return 0;
    unsigned i;
    const cfg_key_t *k = find_key(section, name, &i);
    /* inih reads an indented line after a key as more of that key's value
     * (called again with the same name): not a format libpa10 has. */
    if (k && l->indented && l->last_key == i + 1) {
        fail(l, l->line,
             "syntax error: an indented line continues the value of '%s' (multi-line values "
             "are not supported; remove the indentation)",
             name);
        return 0;
    }
    if (k)
        l->last_key = i + 1;
    if (!k) {
        if (!*section)
            fail(l, l->line, "key '%s' outside any section (start with [arm])", name);
        else if (!known_section(section))
            fail(l, l->line, "unknown section [%s]", section);
        else
            fail(l, l->line, "unknown key '%s' in section [%s]", name, section);
        return 0;
    }
    if (l->seen[i]) {
        fail(l, l->line, "duplicate key '%s' in section [%s]", name, section);
        return 0;
    }
    l->seen[i] = true;
    /* inih strips comments after ';'; a '#' after a space or tab starts one
     * too (docs/configuration.md). A '#' inside a word stays (fault:sim:#drop=...). */
    char text[INI_MAX_LINE];
    snprintf(text, sizeof text, "%s", value);
    for (char *p = text; *p; p++) {
        if (*p == '#' && p > text && (p[-1] == ' ' || p[-1] == '\t')) {
            *p = '\0';
            break;
        }
    }
    for (size_t n = strlen(text); n > 0 && (text[n - 1] == ' ' || text[n - 1] == '\t'); n--)
        text[n - 1] = '\0';
    value = text;
    /* The command line is over every file, whichever is read first: a value
     * set from it is kept (the file's is still checked). */
    pa10_config_values_t scratch, *dst = &l->c->v;
    const bool keep = l->c->set[i] && (l->c->origin[i].source == PA10_CONFIG_COMMAND_LINE ||
                                       l->c->origin[i].source == PA10_CONFIG_ENVIRONMENT);
    if (keep) {
        scratch = l->c->v;
        dst = &scratch;
    }
    char why[160];
    if (!parse_value(k, value, dst, why, sizeof why)) {
        fail(l, l->line, "%s.%s: %s", k->section, k->name, why);
        return 0;
    }
    if (keep)
        return 1;
    l->c->set[i] = true;
    l->c->origin[i].source = PA10_CONFIG_FILE;
    l->c->origin[i].file = l->file;
    l->c->origin[i].line = l->line;
    return 1;
}

int pa10_config_load(pa10_config_t *c, const char *path, char *err, size_t cap)
{
    if (!c || !path)
        return PA10_EINVAL;
    if (c->nfiles >= PA10_CONFIG_FILES_MAX || strlen(path) >= PA10_CONFIG_PATH_MAX) {
        msg(err, cap, "%s: too many configuration files or path too long", path);
        return PA10_ECONFIG;
    }
    FILE *f = fopen(path, "r");
    if (!f) {
        msg(err, cap, "%s: %s", path, strerror(errno));
        return PA10_EIO;
    }
    /* Work on a copy: a failed load leaves the configuration as it was. */
    pa10_config_t tmp = *c;
    load_t l;
    memset(&l, 0, sizeof l);
    l.c = &tmp;
    l.path = path;
    l.file = (unsigned char)tmp.nfiles;
    l.f = f;
    l.err = err;
    l.cap = cap;
    strcpy(tmp.files[tmp.nfiles++], path);
    errno = 0;
    int rc = ini_parse_stream(reader, &l, handler, &l);
    fclose(f);
    if (l.read_errno) {
        msg(err, cap, "%s: %s", path, strerror(l.read_errno));
        return PA10_EIO;
    }
    if (rc != 0 || l.failed) {
        /* inih returns the first line it found wrong, ours included; a line
         * before the first error we recorded is one of its syntax errors. */
        if (rc > 0 && (!l.failed || (unsigned)rc < l.fail_line))
            msg(err, cap, "%s:%d: syntax error (want [section] or key = value)", path, rc);
        else if (!l.failed)
            msg(err, cap, "%s: cannot be parsed", path);
        return PA10_ECONFIG;
    }
    *c = tmp;
    return PA10_OK;
}

/*
 * Read a default location if there is a file there: a missing file (or
 * directory on the way) is skipped; one that exists but cannot be read is
 * an error, not silently left out (it may be the file lowering the limits).
 */
static int load_if_present(pa10_config_t *c, const char *path, char *err, size_t cap)
{
    struct stat st;
    if (stat(path, &st) != 0 && (errno == ENOENT || errno == ENOTDIR))
        return PA10_OK;
    return pa10_config_load(c, path, err, cap);
}

int pa10_config_load_default(pa10_config_t *c, char *err, size_t cap)
{
    if (!c)
        return PA10_EINVAL;
    const char *system = getenv("PA10_CONFIG_SYSTEM");
    if (!system)
        system = PA10_CONFIG_SYSTEM;
    int rc = load_if_present(c, system, err, cap);
    if (rc)
        return rc;
    char user[PA10_CONFIG_PATH_MAX];
    const char *xdg = getenv("XDG_CONFIG_HOME");
    const char *home = getenv("HOME");
    int n;
    if (xdg && *xdg)
        n = snprintf(user, sizeof user, "%s/pa10/pa10.conf", xdg);
    else if (home && *home)
        n = snprintf(user, sizeof user, "%s/.config/pa10/pa10.conf", home);
    else
        return PA10_OK;
    if (n < 0 || (size_t)n >= sizeof user) {
        msg(err, cap, "%s/...: the user's configuration path is too long",
            xdg && *xdg ? xdg : home);
        return PA10_ECONFIG;
    }
    return load_if_present(c, user, err, cap);
}

int pa10_config_set(pa10_config_t *c, const char *key, const char *value,
                    pa10_config_source_t source, char *err, size_t cap)
{
    if (!c || !key || !value)
        return PA10_EINVAL;
    const char *dot = strchr(key, '.');
    char section[16];
    if (!dot || (size_t)(dot - key) >= sizeof section) {
        msg(err, cap, "'%s': want section.key, e.g. arm.rate", key);
        return PA10_ECONFIG;
    }
    memcpy(section, key, (size_t)(dot - key));
    section[dot - key] = '\0';
    unsigned i;
    const cfg_key_t *k = find_key(section, dot + 1, &i);
    if (!k) {
        msg(err, cap, "unknown setting '%s'", key);
        return PA10_ECONFIG;
    }
    pa10_config_values_t v = c->v;
    char why[160];
    if (!parse_value(k, value, &v, why, sizeof why)) {
        msg(err, cap, "%s.%s: %s", k->section, k->name, why);
        return PA10_ECONFIG;
    }
    /* The environment is under the command line: checked, but not taken
     * over a value the command line set. */
    if (source == PA10_CONFIG_ENVIRONMENT && c->set[i] &&
        c->origin[i].source == PA10_CONFIG_COMMAND_LINE)
        return PA10_OK;
    c->v = v;
    c->set[i] = true;
    c->origin[i].source = source;
    c->origin[i].file = 0;
    c->origin[i].line = 0;
    return PA10_OK;
}

/* ---- resolving into options ------------------------------------------------ */

static void where(const pa10_config_t *c, unsigned i, char *buf, size_t cap)
{
    const pa10_config_origin_t *o = &c->origin[i];
    if (!c->set[i] || o->source == PA10_CONFIG_DEFAULT)
        snprintf(buf, cap, "default");
    else if (o->source == PA10_CONFIG_COMMAND_LINE)
        snprintf(buf, cap, "command line");
    else if (o->source == PA10_CONFIG_ENVIRONMENT)
        snprintf(buf, cap, "environment");
    else
        snprintf(buf, cap, "%s:%u", c->files[o->file], o->line);
}

static unsigned index_of(const char *section, const char *name)
{
    unsigned i = 0;
    find_key(section, name, &i);
    return i;
}

int pa10_config_options(const pa10_config_t *c, pa10_options_t *o, char *err, size_t cap)
{
    if (!c || !o)
        return PA10_EINVAL;
    const pa10_config_values_t *v = &c->v;
    pa10_options_default(o);
    pa10_variant_t variant = v->variant == 6 ? PA10_VARIANT_6C : PA10_VARIANT_7C;
    pa10_joints_default(&o->joints, variant);
    for (unsigned i = 0; i < PA10_AXES; i++) {
        int rc = pa10_joints_lower(&o->joints, i, v->max_speed[i], v->max_accel[i]);
        if (rc) {
            char at[PA10_CONFIG_PATH_MAX + 16];
            where(c, index_of(o->joints.joint[i].name, "max_speed"), at, sizeof at);
            msg(err, cap, "%s: %s speed or acceleration not allowed", at,
                o->joints.joint[i].name);
            return PA10_ECONFIG;
        }
        o->offset[i] = v->offset[i];
        o->sign[i] = (int8_t)v->sign[i];
        o->standby[i] = v->standby[i];
    }
    if (v->speed_scale < 1.0)
        pa10_joints_scale(&o->joints, v->speed_scale);
    o->rate = v->rate;
    o->init_speed = v->init_speed;
    o->setpoint_timeout = v->setpoint_timeout;
    o->reply_deadline = v->reply_deadline;
    o->missed_replies = (unsigned)v->missed_replies;
    o->brake_dwell = v->brake_dwell;
    o->servo_on_dwell = v->servo_on_dwell;
    o->servo_off_dwell = v->servo_off_dwell;
    o->hold_gain = v->hold_gain;
    o->hold_speed = v->hold_speed;
    o->servo_off_word = (uint16_t)v->servo_off_word;
    o->trailer_word = (uint16_t)v->trailer_word;
    o->axis_base = (unsigned)v->axis_base;
    pa10_limit_params_default(&o->limits, 1.0 / o->rate);

    /* The standby posture, in the user's frame, must lie inside the
     * software limits, which stay in the cabinet's frame. */
    for (int i = 0; i < PA10_AXES; i++) {
        double cab = o->sign[i] * o->standby[i] + o->offset[i];
        if (fabs(cab) > o->joints.joint[i].soft_limit) {
            /* Name the standby's line, and the offset's and sign's when they
             * are not the defaults: any of them may be the one to change. */
            const char *axis = o->joints.joint[i].name;
            const unsigned ks = index_of("arm", "standby"), ko = index_of(axis, "offset"),
                           kg = index_of(axis, "sign");
            char at[PA10_CONFIG_PATH_MAX + 16], loc[PA10_CONFIG_PATH_MAX + 16];
            char how[2 * PA10_CONFIG_PATH_MAX + 96] = "";
            size_t n = 0;
            if (!c->set[ks])
                n += (size_t)snprintf(how + n, sizeof how - n, ", default");
            if (c->set[ko]) {
                where(c, ko, loc, sizeof loc);
                n += (size_t)snprintf(how + n, sizeof how - n, ", %s.offset %g at %s", axis,
                                      o->offset[i], loc);
            }
            if (c->set[kg] && n < sizeof how) {
                where(c, kg, loc, sizeof loc);
                snprintf(how + n, sizeof how - n, ", %s.sign %d at %s", axis, o->sign[i], loc);
            }
            where(c, c->set[ks] || !(c->set[ko] || c->set[kg]) ? ks : c->set[ko] ? ko : kg, at,
                  sizeof at);
            msg(err, cap,
                "%s: arm.standby: %s standby %g rad (%s) is %g rad in the cabinet's frame, "
                "beyond its software limit of %g rad",
                at, axis, o->standby[i], how[0] ? how + 2 : "no offset", cab,
                o->joints.joint[i].soft_limit);
            return PA10_ECONFIG;
        }
    }

    pa10_config_sim_params(c, &o->sim_params);
    o->sim_params_set = true;
    return PA10_OK;
}

int pa10_config_sim_params(const pa10_config_t *c, pa10_sim_params_t *sp)
{
    if (!c || !sp)
        return PA10_EINVAL;
    const pa10_config_values_t *v = &c->v;
    pa10_variant_t variant = v->variant == 6 ? PA10_VARIANT_6C : PA10_VARIANT_7C;
    if (v->sim_params)
        pa10_sim_params_worst(sp, variant);
    else
        pa10_sim_params_default(sp, variant);
    if (c->set[index_of("sim", "watchdog")])
        sp->watchdog = v->sim_watchdog;
    if (c->set[index_of("sim", "lag")])
        for (int i = 0; i < PA10_AXES; i++)
            sp->lag[i] = v->sim_lag;
    if (c->set[index_of("sim", "brake_engage_delay")])
        sp->brake_engage_delay = v->sim_brake_engage_delay;
    if (c->set[index_of("sim", "brake_release_delay")])
        sp->brake_release_delay = v->sim_brake_release_delay;
    if (c->set[index_of("sim", "extended_reply")])
        sp->extended_reply = v->sim_extended_reply != 0.0;
    if (c->set[index_of("sim", "axis_base")])
        sp->axis_base = (unsigned)v->sim_axis_base;
    return PA10_OK;
}

/* ---- the device URI ----------------------------------------------------------- */

#define URI_MAX 255

/* The shortest decimal text that reads back as exactly d (whole numbers without exponent). */
static void shortest(char *buf, size_t cap, double d)
{
    if (d == floor(d) && fabs(d) < 1e15) {
        snprintf(buf, cap, "%.0f", d);
        return;
    }
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(buf, cap, "%.*g", prec, d);
        if (strtod(buf, NULL) == d)
            return;
    }
}

/* Does the option list [p, end) ("k=v&k=v") give `key`? */
static bool has_option(const char *p, const char *end, const char *key)
{
    const size_t n = strlen(key);
    while (p < end) {
        const char *stop = memchr(p, '&', (size_t)(end - p));
        if (!stop)
            stop = end;
        const char *eq = memchr(p, '=', (size_t)(stop - p));
        const char *kend = eq ? eq : stop;
        if ((size_t)(kend - p) == n && !memcmp(p, key, n))
            return true;
        p = stop + 1;
    }
    return false;
}

typedef struct outbuf {
    char *p;
    size_t len, cap;
    bool overflow;
} outbuf_t;

static void put(outbuf_t *o, const char *s, size_t n)
{
    if (o->len + n >= o->cap) {
        o->overflow = true;
        return;
    }
    memcpy(o->p + o->len, s, n);
    o->len += n;
    o->p[o->len] = '\0';
}

static void puts_(outbuf_t *o, const char *s)
{
    put(o, s, strlen(s));
}

/* Append the URI [src, src+len) with its transport section's keys; *section names it. */
static void expand_uri(const pa10_config_t *c, const char *src, size_t len, outbuf_t *o,
                       int depth, const char **section)
{
    const char *colon = memchr(src, ':', len);
    const size_t slen = colon ? (size_t)(colon - src) : 0;
    if (colon && slen == 5 && !memcmp(src, "fault", 5) && depth < 4) {
        /* fault:INNER#options: the wrapper's options follow the last '#' */
        const char *hash = NULL;
        for (const char *p = colon + 1; p < src + len; p++)
            if (*p == '#')
                hash = p;
        const char *inner_end = hash ? hash : src + len;
        put(o, src, slen + 1);
        expand_uri(c, colon + 1, (size_t)(inner_end - (colon + 1)), o, depth + 1, section);
        put(o, inner_end, (size_t)(src + len - inner_end));
        return;
    }
    const char *sec = NULL;
    if (colon && slen == 3 && !memcmp(src, "udp", 3))
        sec = "udp";
    else if (colon && slen == 6 && !memcmp(src, "serial", 6))
        sec = "serial";
    put(o, src, len);
    if (!sec)
        return;
    const char *q = memchr(src, '?', len);
    const char *sep = q ? (q + 1 == src + len ? "" : "&") : "?";
    for (unsigned i = 0; i < NKEYS; i++) {
        const cfg_key_t *k = &keys[i];
        if (strcmp(k->section, sec) || !c->set[i] || (q && has_option(q + 1, src + len, k->name)))
            continue;
        char val[40];
        const double d = *(const double *)field(&c->v, k);
        if (k->type == T_BOOL)
            snprintf(val, sizeof val, "%d", d != 0.0);
        else if (k->type == T_BAUD)
            snprintf(val, sizeof val, "%.0f", d);
        else
            shortest(val, sizeof val, d);
        puts_(o, sep);
        puts_(o, k->name);
        puts_(o, "=");
        puts_(o, val);
        sep = "&";
        *section = sec;
    }
}

int pa10_config_device(const pa10_config_t *c, char *uri, size_t cap, char *err, size_t errcap)
{
    if (!c || !uri || !cap)
        return PA10_EINVAL;
    char buf[2 * PA10_CONFIG_PATH_MAX];
    outbuf_t o = {buf, 0, sizeof buf, false};
    buf[0] = '\0';
    const char *section = NULL;
    expand_uri(c, c->v.device, strlen(c->v.device), &o, 0, &section);
    if (o.overflow || o.len > URI_MAX) {
        char at[PA10_CONFIG_PATH_MAX + 16];
        where(c, index_of("arm", "device"), at, sizeof at);
        msg(err, errcap,
            "%s: arm.device with the options of [%s] appended is longer than a URI's %d "
            "characters",
            at, section ? section : "?", URI_MAX);
        return PA10_ECONFIG;
    }
    if (o.len >= cap) {
        msg(err, errcap, "the device URI needs %zu bytes, the buffer has %zu", o.len + 1, cap);
        return PA10_ECONFIG;
    }
    memcpy(uri, buf, o.len + 1);
    return PA10_OK;
}

int pa10_config_describe(const pa10_config_t *c, unsigned i, char *name, size_t ncap,
                         char *value, size_t vcap, char *origin, size_t ocap)
{
    if (!c || i >= NKEYS || !name || !value || !origin)
        return PA10_EINVAL;
    const cfg_key_t *k = &keys[i];
    snprintf(name, ncap, "%s.%s", k->section, k->name);
    const void *f = field(&c->v, k);
    const double d =
        (is_text(k) || k->type == T_VARIANT || k->type == T_PARAMS) ? 0.0 : *(const double *)f;
    switch (k->type) {
    case T_STRING:
    case T_LISTEN:
        snprintf(value, vcap, "%s", (const char *)f);
        break;
    case T_VARIANT:
        snprintf(value, vcap, "%dc", *(const int *)f);
        break;
    case T_PARAMS:
        snprintf(value, vcap, "%s", *(const int *)f ? "worst" : "default");
        break;
    case T_BOOL:
        snprintf(value, vcap, "%s", d != 0.0 ? "true" : "false");
        break;
    case T_SERVO_OFF:
        snprintf(value, vcap, "0x%04x", (unsigned)d);
        break;
    case T_VECTOR: {
        const double *vec = f;
        snprintf(value, vcap, "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g", vec[0], vec[1], vec[2],
                 vec[3], vec[4], vec[5], vec[6]);
        break;
    }
    default:
        if (!strcmp(k->name, "trailer_word"))
            snprintf(value, vcap, "0x%04x", (unsigned)d);
        else
            snprintf(value, vcap, "%.10g", d);
        break;
    }
    where(c, i, origin, ocap);
    return PA10_OK;
}

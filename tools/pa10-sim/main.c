/*
 * pa10-sim: the simulated PA10 cabinet as a device in its own process.
 *
 * Runs the cabinet model (<pa10/sim.h>) on this process's CLOCK_MONOTONIC
 * and serves it over UDP (one payload per datagram, each answered to its
 * sender) or over a pseudo-terminal it creates (the serial framing of
 * <pa10/framing.h>). Faults are injected on the device side by the
 * library's fault wrapper (pa10_fault_wrap) around the daemon's link to
 * the model. docs/pa10-sim.1 is the manual.
 *
 * Settings come from the configuration files libpa10 reads (<pa10/config.h>,
 * docs/configuration.md): the system's and the user's, then each --config
 * FILE; the daemon's own keys are in [pa10-sim], the model's in [sim] (and
 * arm.variant); a command-line option is a command-line setting of its key,
 * over every file. The start state (--angles, --alarm, the switches, --pin)
 * is command line only.
 */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <math.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <pa10/config.h>
#include <pa10/fault.h>
#include <pa10/framing.h>
#include <pa10/pa10.h>
#include <pa10/sim.h>

#include "pa10sim.h"
#include "settings.h"

#define PROG "pa10-sim"
#define PI 3.14159265358979323846

static volatile sig_atomic_t stop_signal, dump_request;

static void on_stop(int sig)
{
    stop_signal = sig;
}

static void on_usr1(int sig)
{
    (void)sig;
    dump_request = 1;
}

/* ---- options ---------------------------------------------------------------- */

#define SETTINGS_MAX 64

typedef struct config {
    /* as given on the command line */
    const char *files[PA10_CONFIG_FILES_MAX]; /* --config FILE */
    unsigned nfiles;
    struct {
        const char *opt;
        const char *key;
        char value[64]; /* durations in seconds */
        const char *text; /* the value as given (strings) */
    } set[SETTINGS_MAX];
    unsigned nset;
    /* resolved (the configuration) */
    pa10_config_t cf;
    const char *listen;
    int listen_code; /* exit code of a bad listen URI: 2 from the command line, else 1 */
    const char *ready_file;
    const char *state_file;
    const char *fault;
    int fault_code;
    pa10_sim_params_t params;
    double duration;
    unsigned long priority;
    bool quiet;
    /* the start state: command line only */
    pa10_sim_start_t start;
    bool sw[4];
    bool pinned[PA10_AXES];
} config_t;

static void usage(FILE *f)
{
    fprintf(f,
            "usage: " PROG " [OPTIONS]\n"
            "Serve the simulated PA10 cabinet over UDP or a serial pseudo-terminal.\n\n"
            "      --config FILE       read FILE after the system's and the user's\n"
            "                          configuration (repeatable); options override files\n"
            "  -l, --listen URI        udp://HOST:PORT (default udp://127.0.0.1:7010; port 0 =\n"
            "                          any free port) or pty (a new pseudo-terminal)\n"
            "  -r, --ready-file PATH   once serving, write the URI a host opens (atomically)\n"
            "  -s, --state-file PATH   write the model's state and counters on SIGUSR1 and at exit\n"
            "  -f, --fault OPTS        inject faults into replies: the options of fault:URI#OPTS,\n"
            "                          e.g. 'drop=0.1&seed=3'\n"
            "      --params SET        default or worst (the worst plausible parameters)\n"
            "      --variant V         7c (default) or 6c\n"
            "      --watchdog DUR      the cabinet's watchdog (default 6ms)\n"
            "      --lag DUR           speed-lag time constant of every axis\n"
            "      --extended          84-byte replies with the inputs (default 74)\n"
            "      --axis-base N       numbering of the A command: 1 (default) or 0\n"
            "      --angles A,..,A     start angles in degrees, S1..W2 (7 numbers)\n"
            "      --alarm AXIS:CODE   start with an alarm code on an axis (1..7)\n"
            "      --brakes-released   start in brake-release mode\n"
            "      --estop, --deadman, --teach, --limit-switch\n"
            "                          switch inputs: emergency stop pressed, dead-man held,\n"
            "                          teaching switch closed, limit switch tripped\n"
            "      --pin AXIS          the joint cannot move (1..7)\n"
            "      --duration DUR      exit after DUR (default: run until SIGTERM/SIGINT)\n"
            "      --priority N        run with SCHED_FIFO priority N (1..99; default: normal)\n"
            "  -q, --quiet             no status lines\n"
            "  -h, --help, -V, --version\n\n"
            "Durations take ns, us, ms or s (bare numbers are seconds). Output: one line\n"
            "'ready URI' when serving; 'status key=value ...' on SIGUSR1.\n"
            "Configuration keys: [pa10-sim] listen, ready_file, state_file, fault, priority,\n"
            "duration, quiet; [sim] params, watchdog, lag, extended_reply, axis_base (and\n"
            "the brake delays); [arm] variant. See pa10-sim(1).\n");
}

__attribute__((format(printf, 1, 2))) static int fail_usage(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, PROG ": ");
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nTry '" PROG " --help'.\n");
    return 2;
}

static int parse_duration(const char *s, double *out)
{
    char *e;
    errno = 0;
    double v = strtod(s, &e);
    if (e == s || errno || !isfinite(v) || v < 0)
        return -1;
    double k;
    if (!strcmp(e, "") || !strcmp(e, "s"))
        k = 1;
    else if (!strcmp(e, "ms"))
        k = 1e-3;
    else if (!strcmp(e, "us"))
        k = 1e-6;
    else if (!strcmp(e, "ns"))
        k = 1e-9;
    else
        return -1;
    *out = v * k;
    return 0;
}

static int parse_uint(const char *s, unsigned long lo, unsigned long hi, unsigned long *out)
{
    char *e;
    errno = 0;
    if (*s == '-' || *s == '+')
        return -1;
    unsigned long v = strtoul(s, &e, 10);
    if (e == s || *e || errno || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static int parse_angles(const char *s, double out[PA10_AXES])
{
    const char *p = s;
    for (int i = 0; i < PA10_AXES; i++) {
        char *e;
        errno = 0;
        double v = strtod(p, &e);
        if (e == p || errno || !isfinite(v))
            return -1;
        out[i] = v * PI / 180.0;
        p = e;
        if (i < PA10_AXES - 1) {
            if (*p != ',')
                return -1;
            p++;
        }
    }
    return *p ? -1 : 0;
}

enum {
    OPT_PARAMS = 256,
    OPT_VARIANT,
    OPT_WATCHDOG,
    OPT_LAG,
    OPT_EXTENDED,
    OPT_AXIS_BASE,
    OPT_ANGLES,
    OPT_ALARM,
    OPT_BRAKES,
    OPT_ESTOP,
    OPT_DEADMAN,
    OPT_TEACH,
    OPT_LIMIT,
    OPT_PIN,
    OPT_DURATION,
    OPT_PRIORITY,
    OPT_CONFIG
};

/* A command-line setting of a configuration key; `value` is copied (at most 63 bytes)
 * unless `text` is given, which is used as it is. */
static int add_setting(config_t *c, const char *opt, const char *key, const char *value,
                       const char *text)
{
    if (c->nset >= SETTINGS_MAX)
        return fail_usage("too many options");
    c->set[c->nset].opt = opt;
    c->set[c->nset].key = key;
    snprintf(c->set[c->nset].value, sizeof c->set[c->nset].value, "%s", value ? value : "");
    c->set[c->nset].text = text;
    c->nset++;
    return 0;
}

/* A duration option as a setting of `key`, in seconds. */
static int duration_setting(config_t *c, const char *opt, const char *key, const char *arg)
{
    double v;
    if (parse_duration(arg, &v))
        return fail_usage("%s: '%s' is not a duration (ns, us, ms or s)", opt, arg);
    char num[64];
    snprintf(num, sizeof num, "%.17g", v);
    return add_setting(c, opt, key, num, NULL);
}

static int index_of(const pa10_config_t *cf, const char *name)
{
    for (unsigned i = 0; i < pa10_config_keys(cf); i++) {
        char n[64], v[8], o[8];
        if (pa10_config_describe(cf, i, n, sizeof n, v, sizeof v, o, sizeof o) == 0 &&
            !strcmp(n, name))
            return (int)i;
    }
    return -1;
}

static bool from_command_line(const pa10_config_t *cf, const char *name)
{
    int i = index_of(cf, name);
    return i >= 0 && cf->set[i] && cf->origin[i].source == PA10_CONFIG_COMMAND_LINE;
}

/* The configuration: files, then the options; then the daemon's settings from it. */
static int resolve(config_t *c)
{
    char err[1024];
    pa10_config_t *cf = &c->cf;
    static pa10sim_settings_t ps; /* [pa10-sim] */
    static pa10_config_section_t psec;
    psec = pa10sim_section(&ps);
    pa10_config_init(cf);
    pa10_config_register(cf, &psec);
    int rc = pa10_config_load_default(cf, err, sizeof err);
    for (unsigned k = 0; !rc && k < c->nfiles; k++)
        rc = pa10_config_load(cf, c->files[k], err, sizeof err);
    if (rc) {
        fprintf(stderr, PROG ": %s\n", err);
        return 1;
    }
    for (unsigned k = 0; k < c->nset; k++) {
        const char *v = c->set[k].text ? c->set[k].text : c->set[k].value;
        if (pa10_config_set(cf, c->set[k].key, v, PA10_CONFIG_COMMAND_LINE, err, sizeof err))
            return fail_usage("%s: %s", c->set[k].opt, err);
    }
    const pa10sim_settings_t *v = &ps;
    c->listen = v->listen;
    c->listen_code = from_command_line(cf, "pa10-sim.listen") ? 2 : 1;
    c->ready_file = v->ready_file[0] ? v->ready_file : NULL;
    c->state_file = v->state_file[0] ? v->state_file : NULL;
    c->fault = v->fault[0] ? v->fault : NULL;
    c->fault_code = from_command_line(cf, "pa10-sim.fault") ? 2 : 1;
    c->priority = (unsigned long)v->priority;
    c->duration = v->duration;
    c->quiet = v->quiet;
    pa10_config_sim_params(cf, &c->params);
    return 0;
}

static int parse_args(int argc, char **argv, config_t *c)
{
    static const struct option longs[] = {
        {"listen", required_argument, NULL, 'l'},
        {"ready-file", required_argument, NULL, 'r'},
        {"state-file", required_argument, NULL, 's'},
        {"fault", required_argument, NULL, 'f'},
        {"params", required_argument, NULL, OPT_PARAMS},
        {"variant", required_argument, NULL, OPT_VARIANT},
        {"watchdog", required_argument, NULL, OPT_WATCHDOG},
        {"lag", required_argument, NULL, OPT_LAG},
        {"extended", no_argument, NULL, OPT_EXTENDED},
        {"axis-base", required_argument, NULL, OPT_AXIS_BASE},
        {"angles", required_argument, NULL, OPT_ANGLES},
        {"alarm", required_argument, NULL, OPT_ALARM},
        {"brakes-released", no_argument, NULL, OPT_BRAKES},
        {"estop", no_argument, NULL, OPT_ESTOP},
        {"deadman", no_argument, NULL, OPT_DEADMAN},
        {"teach", no_argument, NULL, OPT_TEACH},
        {"limit-switch", no_argument, NULL, OPT_LIMIT},
        {"pin", required_argument, NULL, OPT_PIN},
        {"duration", required_argument, NULL, OPT_DURATION},
        {"priority", required_argument, NULL, OPT_PRIORITY},
        {"quiet", no_argument, NULL, 'q'},
        {"config", required_argument, NULL, OPT_CONFIG},
        {"help", no_argument, NULL, 'h'},
        {"version", no_argument, NULL, 'V'},
        {NULL, 0, NULL, 0},
    };
    memset(c, 0, sizeof *c);
    int ch;
    unsigned long u;
    while ((ch = getopt_long(argc, argv, "l:r:s:f:qhV", longs, NULL)) != -1) {
        int e = 0;
        switch (ch) {
        case 'l':
            e = add_setting(c, "--listen", "pa10-sim.listen", NULL, optarg);
            break;
        case 'r':
            e = add_setting(c, "--ready-file", "pa10-sim.ready_file", NULL, optarg);
            break;
        case 's':
            e = add_setting(c, "--state-file", "pa10-sim.state_file", NULL, optarg);
            break;
        case 'f':
            e = add_setting(c, "--fault", "pa10-sim.fault", NULL, optarg);
            break;
        case 'q':
            e = add_setting(c, "--quiet", "pa10-sim.quiet", "1", NULL);
            break;
        case OPT_CONFIG:
            if (c->nfiles >= PA10_CONFIG_FILES_MAX - 2)
                return fail_usage("more than %d --config files", PA10_CONFIG_FILES_MAX - 2);
            c->files[c->nfiles++] = optarg;
            break;
        case 'h':
            usage(stdout);
            exit(0);
        case 'V':
            printf(PROG " (libpa10) %s\n", pa10_version_string());
            exit(0);
        case OPT_PARAMS:
            if (strcmp(optarg, "worst") && strcmp(optarg, "default"))
                return fail_usage("--params: '%s' is not default or worst", optarg);
            e = add_setting(c, "--params", "sim.params", NULL, optarg);
            break;
        case OPT_VARIANT:
            if (strcmp(optarg, "7c") && strcmp(optarg, "6c"))
                return fail_usage("--variant: '%s' is not 7c or 6c", optarg);
            e = add_setting(c, "--variant", "arm.variant", NULL, optarg);
            break;
        case OPT_WATCHDOG:
            e = duration_setting(c, "--watchdog", "sim.watchdog", optarg);
            break;
        case OPT_LAG:
            e = duration_setting(c, "--lag", "sim.lag", optarg);
            break;
        case OPT_EXTENDED:
            e = add_setting(c, "--extended", "sim.extended_reply", "1", NULL);
            break;
        case OPT_AXIS_BASE:
            if (parse_uint(optarg, 0, 1, &u))
                return fail_usage("--axis-base: '%s' is not 0 or 1", optarg);
            e = add_setting(c, "--axis-base", "sim.axis_base", NULL, optarg);
            break;
        case OPT_ANGLES:
            if (parse_angles(optarg, c->start.angle))
                return fail_usage("--angles: '%s' is not 7 comma-separated degrees", optarg);
            break;
        case OPT_ALARM: {
            char *colon = strchr(optarg, ':');
            unsigned long code;
            if (!colon)
                return fail_usage("--alarm: '%s' is not AXIS:CODE", optarg);
            *colon = '\0';
            if (parse_uint(optarg, 1, PA10_AXES, &u) || parse_uint(colon + 1, 1, 255, &code)) {
                *colon = ':';
                return fail_usage("--alarm: '%s' is not AXIS:CODE (1..7:1..255)", optarg);
            }
            c->start.alarm[u - 1] = (uint8_t)code;
            break;
        }
        case OPT_BRAKES:
            c->start.brakes_released = true;
            break;
        case OPT_ESTOP:
            c->sw[PA10_SW_ESTOP] = true;
            break;
        case OPT_DEADMAN:
            c->sw[PA10_SW_DEADMAN] = true;
            break;
        case OPT_TEACH:
            c->sw[PA10_SW_TEACH] = true;
            break;
        case OPT_LIMIT:
            c->sw[PA10_SW_LIMIT] = true;
            break;
        case OPT_PIN:
            if (parse_uint(optarg, 1, PA10_AXES, &u))
                return fail_usage("--pin: '%s' is not an axis 1..7", optarg);
            c->pinned[u - 1] = true;
            break;
        case OPT_DURATION:
            e = duration_setting(c, "--duration", "pa10-sim.duration", optarg);
            break;
        case OPT_PRIORITY:
            if (parse_uint(optarg, 0, 99, &u))
                return fail_usage("--priority: '%s' is not a priority 1..99 (0: normal)", optarg);
            e = add_setting(c, "--priority", "pa10-sim.priority", NULL, optarg);
            break;
        default:
            fprintf(stderr, "Try '" PROG " --help'.\n");
            return 2;
        }
        if (e)
            return e;
    }
    if (optind < argc)
        return fail_usage("unexpected argument '%s'", argv[optind]);
    return resolve(c);
}

/* ---- time --------------------------------------------------------------------- */

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static uint64_t clk_now(void *ctx)
{
    (void)ctx;
    return mono_ns();
}

static int clk_sleep_until(void *ctx, uint64_t t)
{
    (void)ctx;
    struct timespec ts = {.tv_sec = (time_t)(t / 1000000000u), .tv_nsec = (long)(t % 1000000000u)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
        ;
    return PA10_OK;
}

/* ---- the daemon ---------------------------------------------------------------- */

typedef struct daemon {
    config_t cfg;
    pa10_sim_t model;
    sim_devlink_t dev;
    pa10_t arm; /* holds the (wrapped) device link, for pa10_fault_get_stats */
    const pa10_transport_ops_t *ops;
    void *st;
    bool faults;
    uint64_t t0; /* model time 0 on the monotonic clock */
    /* UDP */
    int sock;
    struct sockaddr_storage peer;
    socklen_t peerlen;
    /* pty */
    int master, slave_hold;
    char slave[128];
    pa10_frame_decoder_t dec;
    char uri[160];
    uint64_t rx_units, tx_units, tx_errors, oversize;
} daemon_t;

static daemon_t D;

static void advance_model(daemon_t *d)
{
    double t = (double)(mono_ns() - d->t0) * 1e-9;
    pa10_sim_state_t s;
    pa10_sim_get_state(&d->model, &s);
    if (t > s.time)
        pa10_sim_advance(&d->model, t - s.time);
}

static int setup_model(daemon_t *d)
{
    const config_t *c = &d->cfg;
    int rc = pa10_sim_init(&d->model, &c->params, &c->start);
    if (rc) {
        fprintf(stderr, PROG ": the start state is not possible: %s\n", pa10_strerror(rc));
        return 1;
    }
    for (unsigned k = 0; k < 4; k++)
        if (c->sw[k])
            pa10_sim_set_switch(&d->model, (pa10_sim_switch_t)k, true);
    for (unsigned i = 0; i < PA10_AXES; i++)
        if (c->pinned[i])
            pa10_sim_pin(&d->model, i, true);
    return 0;
}

/* The device link, wrapped by the fault injector when --fault is given. */
static int setup_link(daemon_t *d, bool crc)
{
    sim_devlink_init(&d->dev, &d->model, crc);
    d->ops = &sim_devlink_ops;
    d->st = &d->dev;
    memset(&d->arm, 0, sizeof d->arm);
    if (d->cfg.fault) {
        size_t size;
        void *storage = pa10_transport_storage(&d->arm, &size);
        int rc = pa10_fault_wrap(&d->arm, storage, size, d->cfg.fault, &sim_devlink_ops, &d->dev,
                                 &d->ops);
        if (rc) {
            fprintf(stderr, PROG ": %s: %s (%s)\n",
                    d->cfg.fault_code == 2 ? "--fault" : "pa10-sim.fault",
                    pa10_error_detail(&d->arm), pa10_strerror(rc));
            return d->cfg.fault_code;
        }
        d->st = storage;
        d->faults = true;
    }
    pa10_options_t o;
    pa10_options_default(&o);
    o.force_rate = true;
    pa10_clock_t clk = {clk_now, clk_sleep_until, NULL};
    int rc = pa10_attach(&d->arm, d->ops, d->st, &clk, &o);
    if (rc) {
        fprintf(stderr, PROG ": cannot attach the device link: %s\n", pa10_strerror(rc));
        return 1;
    }
    return 0;
}

/* A listen URI that cannot be served: a usage error from the command line, else 1. */
static int bad_listen(const daemon_t *d, const char *spec, const char *what)
{
    if (d->cfg.listen_code == 2)
        return fail_usage("--listen: '%s' %s", spec, what);
    fprintf(stderr, PROG ": pa10-sim.listen: '%s' %s\n", spec, what);
    return 1;
}

static int open_udp(daemon_t *d, const char *spec)
{
    char host[128], port[16];
    const char *p = spec + strlen("udp://");
    const char *hb = p, *he, *colon;
    if (*p == '[') {
        hb = p + 1;
        he = strchr(hb, ']');
        if (!he || he[1] != ':')
            return bad_listen(d, spec, "is not udp://[IPV6]:PORT");
        colon = he + 1;
    } else {
        colon = strrchr(p, ':');
        he = colon;
        if (!colon)
            return bad_listen(d, spec, "is not udp://HOST:PORT");
    }
    size_t hl = (size_t)(he - hb);
    if (hl == 0 || hl >= sizeof host || strlen(colon + 1) >= sizeof port || !colon[1])
        return bad_listen(d, spec, "is not udp://HOST:PORT");
    memcpy(host, hb, hl);
    host[hl] = '\0';
    strcpy(port, colon + 1);
    unsigned long pn;
    if (parse_uint(port, 0, 65535, &pn))
        return bad_listen(d, spec, "has a bad port");

    struct addrinfo hints, *res;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_DGRAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    int g = getaddrinfo(host, port, &hints, &res);
    if (g) {
        fprintf(stderr, PROG ": --listen: cannot resolve '%s': %s\n", host, gai_strerror(g));
        return 1;
    }
    int fd = -1, err = 0;
    for (struct addrinfo *ai = res; ai; ai = ai->ai_next) {
        fd = socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC,
                    ai->ai_protocol);
        if (fd < 0) {
            err = errno;
            continue;
        }
        if (bind(fd, ai->ai_addr, ai->ai_addrlen) == 0)
            break;
        err = errno;
        close(fd);
        fd = -1;
    }
    freeaddrinfo(res);
    if (fd < 0) {
        fprintf(stderr, PROG ": cannot bind %s: %s\n", spec, strerror(err));
        return 1;
    }
    struct sockaddr_storage ss;
    socklen_t sl = sizeof ss;
    getsockname(fd, (struct sockaddr *)&ss, &sl);
    unsigned bound = ntohs(ss.ss_family == AF_INET6 ? ((struct sockaddr_in6 *)&ss)->sin6_port
                                                    : ((struct sockaddr_in *)&ss)->sin_port);
    const bool v6 = ss.ss_family == AF_INET6;
    snprintf(d->uri, sizeof d->uri, v6 ? "udp://[%s]:%u" : "udp://%s:%u", host, bound);
    d->sock = fd;
    return 0;
}

static int open_pty(daemon_t *d)
{
    int m = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (m < 0 || grantpt(m) || unlockpt(m) || ptsname_r(m, d->slave, sizeof d->slave)) {
        fprintf(stderr, PROG ": cannot create a pseudo-terminal: %s\n", strerror(errno));
        return 1;
    }
    /* Hold the slave open, so the master never sees a hang-up between host
     * sessions, and put it in raw mode (8N1, no processing). */
    int s = open(d->slave, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (s < 0) {
        fprintf(stderr, PROG ": cannot open %s: %s\n", d->slave, strerror(errno));
        return 1;
    }
    struct termios t;
    if (tcgetattr(s, &t) == 0) {
        cfmakeraw(&t);
        t.c_cflag |= CLOCAL | CREAD;
        t.c_cc[VMIN] = 0;
        t.c_cc[VTIME] = 0;
        tcsetattr(s, TCSANOW, &t);
    }
    if (tcgetattr(m, &t) == 0) {
        cfmakeraw(&t);
        tcsetattr(m, TCSANOW, &t);
    }
    d->master = m;
    d->slave_hold = s;
    pa10_frame_decoder_init(&d->dec);
    snprintf(d->uri, sizeof d->uri, "serial:%s", d->slave);
    return 0;
}

/* Write `text` to `path` atomically: a temporary file, then rename. */
static int write_atomic(const char *path, const char *text)
{
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp)
        return -1;
    FILE *f = fopen(tmp, "w");
    if (!f)
        return -1;
    int bad = fputs(text, f) < 0;
    bad |= fflush(f) != 0;
    bad |= fsync(fileno(f)) != 0;
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, path) != 0) {
        unlink(tmp);
        return -1;
    }
    return 0;
}

/* The model's state and every counter, as key=value lines. */
static void format_state(daemon_t *d, char *buf, size_t cap, char sep)
{
    pa10_sim_state_t s;
    advance_model(d);
    pa10_sim_get_state(&d->model, &s);
    size_t n = 0;
#define PUT(...)                                                          \
    do {                                                                  \
        if (n < cap)                                                      \
            n += (size_t)snprintf(buf + n, cap - n, __VA_ARGS__);         \
    } while (0)
    PUT("time=%.6f%c", s.time, sep);
    PUT("mode=%s%c", pa10_sim_mode_name(s.mode), sep);
    PUT("watchdog_trips=%u%c", (unsigned)s.watchdog_trips, sep);
    PUT("since_command=%.6f%c", s.since_command, sep);
    PUT("commands=%llu%c", (unsigned long long)s.commands, sep);
    PUT("rejected=%llu%c", (unsigned long long)s.rejected, sep);
    PUT("cpu_status=0x%04x%c", (unsigned)s.cpu_status, sep);
    PUT("cpu_alarm=%u%c", (unsigned)s.cpu_alarm, sep);
    const char *names[] = {"angle", "speed", "alarm", "brake", "servo"};
    for (int k = 0; k < 5; k++) {
        PUT("%s=", names[k]);
        for (int i = 0; i < PA10_AXES; i++) {
            const pa10_sim_axis_t *a = &s.axis[i];
            const char *comma = i < PA10_AXES - 1 ? "," : "";
            if (k == 0)
                PUT("%.6f%s", a->angle, comma);
            else if (k == 1)
                PUT("%.6f%s", a->speed, comma);
            else if (k == 2)
                PUT("%u%s", (unsigned)a->alarm, comma);
            else if (k == 3)
                PUT("%d%s", a->brake_engaged ? 1 : 0, comma);
            else
                PUT("%d%s", a->servo_on ? 1 : 0, comma);
        }
        PUT("%c", sep);
    }
    PUT("rx=%llu%ctx=%llu%ctx_errors=%llu%coversize=%llu%c", (unsigned long long)d->rx_units,
        sep, (unsigned long long)d->tx_units, sep, (unsigned long long)d->tx_errors, sep,
        (unsigned long long)d->oversize, sep);
    if (d->master >= 0) {
        pa10_frame_stats_t fs;
        pa10_frame_decoder_stats(&d->dec, &fs);
        PUT("frames=%llu%ccrc_errors=%llu%cframing_errors=%llu%ctoo_long=%llu%ctoo_short=%llu%c",
            (unsigned long long)fs.frames, sep, (unsigned long long)fs.crc_errors, sep,
            (unsigned long long)fs.framing_errors, sep, (unsigned long long)fs.too_long, sep,
            (unsigned long long)fs.too_short, sep);
    }
    pa10_fault_stats_t f;
    if (d->faults && pa10_fault_get_stats(&d->arm, &f) == PA10_OK) {
        PUT("fault_commands=%llu%cfault_replies=%llu%c", (unsigned long long)f.commands, sep,
            (unsigned long long)f.replies, sep);
        PUT("fault_dropped=%llu%cfault_tx_dropped=%llu%cfault_delayed=%llu%c",
            (unsigned long long)f.dropped, sep, (unsigned long long)f.tx_dropped, sep,
            (unsigned long long)f.delayed, sep);
        PUT("fault_duplicated=%llu%cfault_reordered=%llu%cfault_corrupted=%llu%c",
            (unsigned long long)f.duplicated, sep, (unsigned long long)f.reordered, sep,
            (unsigned long long)f.corrupted, sep);
        PUT("fault_truncated=%llu%cfault_bad_cmd=%llu%cfault_seq_replaced=%llu%cfault_cut=%d%c",
            (unsigned long long)f.truncated, sep, (unsigned long long)f.bad_cmd, sep,
            (unsigned long long)f.seq_replaced, sep, f.cut, sep);
    }
#undef PUT
    if (n > 0 && n <= cap && sep == ' ')
        buf[n - 1] = '\0';
}

static void dump_state(daemon_t *d, bool status_line)
{
    static char buf[4096];
    if (d->cfg.state_file) {
        format_state(d, buf, sizeof buf, '\n');
        if (write_atomic(d->cfg.state_file, buf))
            fprintf(stderr, PROG ": cannot write %s: %s\n", d->cfg.state_file, strerror(errno));
    }
    if (status_line && !d->cfg.quiet) {
        format_state(d, buf, sizeof buf, ' ');
        printf("status %s\n", buf);
        fflush(stdout);
    }
}

/* Put one reply (or reply ‖ CRC on a serial line) on the wire. */
static void emit(daemon_t *d, const uint8_t *buf, size_t n)
{
    if (d->sock >= 0) {
        if (!d->peerlen)
            return;
        ssize_t w = sendto(d->sock, buf, n, 0, (struct sockaddr *)&d->peer, d->peerlen);
        if (w == (ssize_t)n)
            d->tx_units++;
        else
            d->tx_errors++;
        return;
    }
    uint8_t fr[PA10_FRAME_WIRE_MAX + 4];
    fr[0] = PA10_FRAME_DELIM;
    int c = pa10_cobs_encode(buf, n, fr + 1, sizeof fr - 2);
    if (c < 0) {
        d->tx_errors++;
        return;
    }
    fr[1 + c] = PA10_FRAME_DELIM;
    size_t len = (size_t)c + 2, off = 0;
    while (off < len) {
        ssize_t w = write(d->master, fr + off, len - off);
        if (w > 0) {
            off += (size_t)w;
        } else if (w < 0 && errno == EINTR) {
            continue;
        } else {
            d->tx_errors++; /* nobody reads the line: the frame is lost */
            return;
        }
    }
    d->tx_units++;
}

/* Hand out every reply that is due now (fault delays, duplicates included). */
static void drain_replies(daemon_t *d)
{
    uint8_t buf[PA10_LEN_MAX + 8];
    for (int guard = 0; guard < 64; guard++) {
        int r = d->ops->recv(d->st, buf, sizeof buf, mono_ns());
        if (r <= 0)
            return;
        emit(d, buf, (size_t)r);
    }
}

static void handle_command(daemon_t *d, const uint8_t *p, size_t n)
{
    d->rx_units++;
    advance_model(d);
    d->ops->send(d->st, p, n);
    drain_replies(d);
}

static void serve_udp(daemon_t *d)
{
    for (;;) {
        uint8_t buf[PA10_LEN_MAX + 1];
        struct sockaddr_storage from;
        socklen_t fl = sizeof from;
        ssize_t n = recvfrom(d->sock, buf, sizeof buf, MSG_TRUNC, (struct sockaddr *)&from, &fl);
        if (n < 0)
            return; /* EAGAIN: all read */
        /* Answer each datagram to its sender (delayed replies go to the
         * latest one: a cabinet has one host). */
        d->peer = from;
        d->peerlen = fl;
        if (n == 0 || (size_t)n > PA10_LEN_MAX) {
            d->oversize++;
            continue;
        }
        handle_command(d, buf, (size_t)n);
    }
}

static void serve_pty(daemon_t *d)
{
    uint8_t buf[512];
    for (;;) {
        ssize_t n = read(d->master, buf, sizeof buf);
        if (n <= 0)
            return;
        for (ssize_t i = 0; i < n; i++) {
            const uint8_t *p;
            size_t len;
            if (pa10_frame_decode_byte(&d->dec, buf[i], &p, &len) == 1) {
                uint8_t cmd[PA10_FRAME_PAYLOAD_MAX];
                memcpy(cmd, p, len);
                handle_command(d, cmd, len);
            }
        }
    }
}

static void cleanup(daemon_t *d)
{
    if (d->cfg.ready_file)
        unlink(d->cfg.ready_file);
    pa10_close(&d->arm);
    if (d->sock >= 0)
        close(d->sock);
    if (d->master >= 0)
        close(d->master);
    if (d->slave_hold >= 0)
        close(d->slave_hold);
}

int main(int argc, char **argv)
{
    daemon_t *d = &D;
    d->sock = d->master = d->slave_hold = -1;
    int rc = parse_args(argc, argv, &d->cfg);
    if (rc)
        return rc;
    setvbuf(stdout, NULL, _IOLBF, 0);

    bool pty = !strcmp(d->cfg.listen, "pty") || !strcmp(d->cfg.listen, "serial:pty");
    if (!pty && strncmp(d->cfg.listen, "udp://", 6) != 0) {
        fprintf(stderr, PROG ": listen '%s' is neither udp://HOST:PORT nor pty\n", d->cfg.listen);
        return d->cfg.listen_code;
    }
    if ((rc = setup_model(d)) != 0 || (rc = setup_link(d, pty)) != 0)
        return rc;
    rc = pty ? open_pty(d) : open_udp(d, d->cfg.listen);
    if (rc) {
        cleanup(d);
        return rc;
    }

    if (d->cfg.priority) {
        /* A host at 1 kHz expects its reply within 0.8 ms: on a busy machine
         * the daemon must not wait behind other work. Not fatal: without the
         * privilege it runs at normal priority and says so. */
        struct sched_param sp = {.sched_priority = (int)d->cfg.priority};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
            fprintf(stderr, PROG ": warning: --priority %lu: %s (running at normal priority)\n",
                    d->cfg.priority, strerror(errno));
    }

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sa.sa_handler = on_usr1;
    sigaction(SIGUSR1, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    d->t0 = mono_ns();
    if (d->cfg.ready_file) {
        char line[200];
        snprintf(line, sizeof line, "%s\n", d->uri);
        if (write_atomic(d->cfg.ready_file, line)) {
            fprintf(stderr, PROG ": cannot write %s: %s\n", d->cfg.ready_file, strerror(errno));
            cleanup(d);
            return 1;
        }
    }
    printf("ready %s\n", d->uri);
    fflush(stdout);

    uint64_t end = d->cfg.duration > 0 ? d->t0 + (uint64_t)(d->cfg.duration * 1e9) : 0;
    int fd = pty ? d->master : d->sock;
    while (!stop_signal) {
        if (end && mono_ns() >= end)
            break;
        if (dump_request) {
            dump_request = 0;
            dump_state(d, true);
        }
        /* At most 1 ms asleep: the model's clock (and its watchdog) keeps
         * running whether or not frames arrive. */
        struct pollfd pfd = {.fd = fd, .events = POLLIN};
        struct timespec ts = {0, 1000000};
        int pr = ppoll(&pfd, 1, &ts, NULL);
        advance_model(d);
        if (pr > 0) {
            /* Read on any event: recvfrom() also clears a pending socket error. */
            if (pty)
                serve_pty(d);
            else
                serve_udp(d);
            if (!(pfd.revents & POLLIN)) {
                /* An error or hang-up without data: do not spin on it. */
                struct timespec nap = {0, 1000000};
                nanosleep(&nap, NULL);
            }
        }
        drain_replies(d);
    }
    dump_state(d, false);
    cleanup(d);
    return 0;
}

/*
 * pa10ctl session (`pa10ctl serve`): owns the link to one device and runs
 * its cycle at the configured rate, forever, until `end` or a signal.
 *
 * One thread, one loop: every iteration is one pa10_cycle() (which waits
 * for the cycle's absolute deadline), then the pending service request is
 * checked with pa10_request_status(), the stream is fed, and the UNIX
 * socket is polled without blocking. Nothing a client does can stop the
 * cycle: service calls that take several cycles run as pa10_request()s.
 *
 * Socket protocol (one line each way, text; docs/pa10ctl.1 has the user's
 * view). Client to session:
 *   ping | status [json] [deg] | angles [deg] | limits [json] [deg] | config
 *   reset | init | off | end | on | move-here | move-to A1..A7 (rad)
 *   flag 0|1|2 | brake-release CONFIRM
 *   stream every=N deg=0|1        then  r CYCLE V1..V7 ... and  fin CYCLE | abort
 * A connection whose stream failed is closed once the error is sent: the
 * rest of what it sent is never read as requests.
 * Session to client:
 *   d TEXT   a line for stdout      w TEXT   a warning for stderr
 *            (config: one "d NAME<TAB>VALUE<TAB>ORIGIN" per key, control
 *            characters as '?')
 *   s rate=HZ timeout=S             the stream is accepted
 *   ok [TEXT]                       done      err CODE TEXT   failed (CODE: pa10_err)
 *
 * Streams: records are queued (at most QUEUE_CAP; the socket's own
 * buffer is the back-pressure beyond that) and exactly one is applied with
 * pa10_set_velocity() in the cycle its CYCLE number comes due, counted
 * from the start of playback. Playback starts once PREFILL_RECORDS or
 * PREFILL_S worth of records are queued, or the input ended. A record that
 * arrives after its cycle is applied at once and shifts the rest (counted
 * as late cycles). At the end, the session commands zero (the arm
 * decelerates within the limits and holds) and answers once it stopped.
 * If the streaming client disappears, the session just stops feeding: the
 * library's setpoint watchdog decelerates and holds.
 */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "modbus.h" /* modbus gateway */
#include "pa10ctl.h"
#include "record.h"

#define MAX_CONNS 16
#define CONN_IN 8192
#define OUT_MAX ((size_t)4 << 20)
#define QUEUE_CAP 1024
#define PREFILL_RECORDS 256
#define PREFILL_S 0.2
#define STOP_SPEED 0.002 /* rad/s: "stopped" at the end of a stream */
#define STOP_MAX_S 2.0

typedef struct conn {
    int fd; /* -1: free slot */
    size_t in_len;
    strbuf_t out;
    unsigned long dropped; /* output lines dropped: client not reading */
    bool closing;          /* read nothing more; close once `out` is sent */
    char in[CONN_IN];
} conn_t;

typedef struct srec {
    uint64_t c;
    double v[PA10_AXES];
} srec_t;

typedef struct stream {
    int owner; /* conn index, -1: no stream */
    size_t head, count;
    bool playing, input_ended, stopping, applied_now, deg, have_last;
    uint64_t end_c, last_c, n, shift, applied, late, stop_cycles;
    unsigned long every;
    srec_t q[QUEUE_CAP];
} stream_t;

typedef struct server {
    const ctl_opts_t *o;
    ctl_paths_t paths;
    pa10_t arm;
    bool arm_open;
    double rate, timeout;
    int lock_fd, listen_fd, ready_fd;
    bool req_pending;
    uint32_t req_waiters; /* conns waiting for the request (bit per conn index) */
    pa10_op_t req_op;
    bool ending, quit;
    int signo;
    double t0;
    ctl_trace_t trace;
    char trace_path[4096];
    conn_t conn[MAX_CONNS];
    stream_t st;
    ctl_modbus_t *gw; /* modbus gateway (modbus.c), or NULL */
    bool req_modbus;  /* modbus gateway: the request is the gateway's (its `end` keeps the session) */
} server_t;

/* ---- logging ------------------------------------------------------------- */

static void slog(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

static void slog(const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    struct tm tm;
    localtime_r(&ts.tv_sec, &tm);
    char when[32];
    strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", &tm);
    fprintf(stderr, "%s.%03ld pa10ctl[%ld]: %s\n", when, ts.tv_nsec / 1000000, (long)getpid(),
            msg);
    fflush(stderr);
}

/* ---- replies --------------------------------------------------------------- */

static void reply(server_t *s, int ci, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

static void reply(server_t *s, int ci, const char *fmt, ...)
{
    if (ci < 0 || s->conn[ci].fd < 0)
        return;
    conn_t *c = &s->conn[ci];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n < 0)
        return;
    if (c->out.len + (size_t)n + 1 > OUT_MAX) {
        c->dropped++;
        return;
    }
    char *line = malloc((size_t)n + 2);
    if (!line) {
        c->dropped++;
        return;
    }
    va_start(ap, fmt);
    vsnprintf(line, (size_t)n + 1, fmt, ap);
    va_end(ap);
    line[n] = '\n';
    sb_add(&c->out, line, (size_t)n + 1);
    free(line);
}

/* An error: "err CODE message" with the state or the detail that explains it. */
static void reply_err(server_t *s, int ci, int rc, const char *what)
{
    char msg[512];
    pa10_state_t state = pa10_get_state(&s->arm);
    if (rc == PA10_ESTATE && state != PA10_STATE_FAULT) {
        snprintf(msg, sizeof msg, "%s: %s (the arm is '%s')", what, pa10_strerror(rc),
                 pa10_state_name(state));
    } else if (rc == PA10_EBUSY && s->req_pending) {
        snprintf(msg, sizeof msg, "%s: %s ('%s' in progress)", what, pa10_strerror(rc),
                 ctl_op_name(s->req_op));
    } else if (rc == PA10_EFAULT || state == PA10_STATE_FAULT) {
        pa10_fault_info_t f;
        pa10_get_fault(&s->arm, &f);
        strbuf_t b;
        sb_init(&b);
        ctl_out_fault(&b, &f);
        snprintf(msg, sizeof msg, "%s: %s: the arm is in fault: %s (`pa10ctl reset` recovers)",
                 what, pa10_strerror(rc), b.p);
        sb_free(&b);
    } else if (rc == PA10_EIO || rc == PA10_ELINK || rc == PA10_ECONFIRM) {
        char m[256];
        snprintf(msg, sizeof msg, "%s: %s", what, ctl_pa10_msg(&s->arm, rc, m, sizeof m));
    } else {
        snprintf(msg, sizeof msg, "%s: %s", what, pa10_strerror(rc));
    }
    reply(s, ci, "err %d %s", rc, msg);
}

/* Multi-line text as "d " lines. */
static void reply_text(server_t *s, int ci, const strbuf_t *b)
{
    const char *p = b->p ? b->p : "";
    while (*p) {
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        reply(s, ci, "d %.*s", (int)n, p);
        p += nl ? n + 1 : n;
    }
}

/* ---- snapshots ---------------------------------------------------------- */

static void snapshot(server_t *s, ctl_status_t *st)
{
    memset(st, 0, sizeof *st);
    st->device = s->o->device;
    st->pid = (long)getpid();
    st->uptime = ctl_now() - s->t0;
    st->rate = s->rate;
    st->setpoint_timeout = s->timeout;
    st->speed_scale = s->o->speed_scale;
    st->trace = s->trace.f ? s->trace_path : NULL;
    st->state = pa10_get_state(&s->arm);
    st->flag = pa10_get_flg(&s->arm);
    st->request = s->req_pending ? s->req_op : PA10_OP_NONE;
    pa10_get_fault(&s->arm, &st->fault);
    pa10_get_feedback(&s->arm, &st->fb);
    pa10_get_angles(&s->arm, st->angle);
    pa10_get_limit_counters(&s->arm, &st->clamps);
    pa10_get_link_stats(&s->arm, &st->link);
    pa10_options_t po;
    pa10_get_options(&s->arm, &po);
    st->joints = po.joints;
    st->streaming = s->st.owner >= 0;
    st->queued = s->st.count;
    st->applied = s->st.applied;
    st->late = s->st.late;
}

/* ---- service requests ------------------------------------------------------ */

/* Reply to every client waiting for the request, and forget them. */
static void reply_waiters(server_t *s, int rc, const char *text)
{
    for (int i = 0; i < MAX_CONNS; i++) {
        if (!(s->req_waiters & (1u << i)))
            continue;
        if (rc == 0)
            reply(s, i, "ok %s", text);
        else if (rc == PA10_ECANCELED)
            reply(s, i, "err %d %s: %s", rc, ctl_op_name(s->req_op), text);
        else
            reply_err(s, i, rc, ctl_op_name(s->req_op));
    }
    s->req_waiters = 0;
}

/*
 * A multi-cycle service call as a request the cycle progresses. The same
 * call asked again while it runs (two `reset`s at once) joins it; reset,
 * init and end supersede another request (whose clients are told so).
 */
static void start_request(server_t *s, int ci, pa10_op_t op, const double *arg)
{
    if (s->req_pending && s->req_op == op && op != PA10_OP_MOVE_TO) {
        s->req_waiters |= 1u << ci;
        s->req_modbus = false; /* modbus gateway */
        return;
    }
    if (s->req_pending && s->req_op == PA10_OP_END) {
        reply(s, ci, "err %d %s: the session is ending", PA10_EBUSY, ctl_op_name(op));
        return;
    }
    bool preempt = op == PA10_OP_END || op == PA10_OP_RESET || op == PA10_OP_INIT;
    int rc = pa10_request(&s->arm, op, arg);
    if (rc) {
        reply_err(s, ci, rc, ctl_op_name(op));
        return;
    }
    if (s->req_pending && preempt) {
        char why[64];
        snprintf(why, sizeof why, "superseded by %s", ctl_op_name(op));
        reply_waiters(s, PA10_ECANCELED, why);
    }
    s->req_pending = true;
    s->req_waiters = 1u << ci;
    s->req_op = op;
    s->req_modbus = false; /* modbus gateway */
    slog("%s started", ctl_op_name(op));
}

/* ---- modbus gateway: its service requests (tools/pa10ctl/modbus.h) ---- */
static int modbus_request(void *ctx, pa10_op_t op)
{
    server_t *s = ctx;
    if (s->req_pending && s->req_op == op)
        return 0; /* joins it, as a second `pa10ctl reset` would */
    if (s->req_pending && s->req_op == PA10_OP_END && !s->req_modbus)
        return PA10_EBUSY; /* the session is ending */
    int rc = pa10_request(&s->arm, op, NULL);
    if (rc)
        return rc;
    if (s->req_pending)
        reply_waiters(s, PA10_ECANCELED, "superseded by a Modbus command");
    s->req_pending = true;
    s->req_waiters = 0;
    s->req_op = op;
    s->req_modbus = true;
    slog("%s started (Modbus)", ctl_op_name(op));
    return 0;
}

static void check_request(server_t *s)
{
    if (!s->req_pending)
        return;
    int st = pa10_request_status(&s->arm);
    if (st == 1)
        return;
    s->req_pending = false;
    char pid[32];
    snprintf(pid, sizeof pid, "%ld", (long)getpid()); /* `end` waits for this pid to go */
    if (st == 0)
        slog("%s done: %s", ctl_op_name(s->req_op), pa10_state_name(pa10_get_state(&s->arm)));
    else
        slog("%s failed: %s", ctl_op_name(s->req_op), pa10_strerror(st));
    reply_waiters(s, st, pid);
    if ((s->req_op == PA10_OP_END || pa10_get_state(&s->arm) == PA10_STATE_ENDED) &&
        !s->req_modbus) /* modbus gateway: its `end` keeps the session */
        s->quit = true;
}

/* ---- streams -------------------------------------------------------------- */

static void stream_clear(server_t *s)
{
    stream_t *t = &s->st;
    t->owner = -1;
    t->head = t->count = 0;
    t->playing = t->input_ended = t->stopping = t->applied_now = t->have_last = false;
}

static void command_zero(server_t *s)
{
    static const double zero[PA10_AXES];
    if (pa10_get_state(&s->arm) == PA10_STATE_ACTIVE)
        pa10_set_velocity(&s->arm, zero);
}

static void stream_fail(server_t *s, int rc, const char *msg)
{
    slog("stream stopped: %s", msg);
    reply(s, s->st.owner, "err %d stream stopped: %s", rc, msg);
    s->conn[s->st.owner].closing = true;
    s->conn[s->st.owner].in_len = 0;
    command_zero(s);
    stream_clear(s);
}

static void stream_begin(server_t *s, int ci, char **tok, int ntok)
{
    stream_t *t = &s->st;
    if (t->owner >= 0) {
        reply(s, ci, "err %d another stream is playing", PA10_EBUSY);
        return;
    }
    unsigned long every = 0;
    bool deg = false;
    for (int i = 1; i < ntok; i++) {
        if (strncmp(tok[i], "every=", 6) == 0 &&
            ctl_parse_ulong(tok[i] + 6, 0, 1000000000, &every) == 0)
            continue;
        if (strcmp(tok[i], "deg=1") == 0 || strcmp(tok[i], "deg=0") == 0) {
            deg = tok[i][4] == '1';
            continue;
        }
        reply(s, ci, "err %d bad stream option '%s'", PA10_EINVAL, tok[i]);
        return;
    }
    pa10_state_t state = pa10_get_state(&s->arm);
    if (s->req_pending) {
        reply(s, ci, "err %d %s in progress: wait for it", PA10_EBUSY, ctl_op_name(s->req_op));
        return;
    }
    if (state == PA10_STATE_FAULT) {
        reply_err(s, ci, PA10_EFAULT, "stream");
        return;
    }
    if (state != PA10_STATE_ACTIVE) {
        reply(s, ci, "err %d the arm is '%s', not 'active': run `pa10ctl on` first", PA10_ESTATE,
              pa10_state_name(state));
        return;
    }
    stream_clear(s);
    t->owner = ci;
    t->every = every;
    t->deg = deg;
    t->n = t->shift = t->applied = t->late = t->stop_cycles = 0;
    t->end_c = t->last_c = 0;
    if (pa10_get_flg(&s->arm))
        reply(s, ci, "w the interrupt flag is on: records are dropped until `pa10ctl flag 0`");
    reply(s, ci, "s rate=%.17g timeout=%.17g", s->rate, s->timeout);
    slog("stream started (every=%lu)", every);
}

/* A cycle number sent as a number: a non-negative integer below 2^53. */
static bool cycle_number(double v, uint64_t *out)
{
    if (!(v >= 0.0) || v >= 9007199254740992.0 || v != floor(v))
        return false;
    *out = (uint64_t)v;
    return true;
}

/* One line from the streaming client. Returns false on a protocol error. */
static bool stream_line(server_t *s, const char *line, size_t n)
{
    stream_t *t = &s->st;
    if (n >= 2 && line[0] == 'r' && line[1] == ' ') {
        record_t rec;
        uint64_t c;
        if (t->input_ended || record_parse(line + 2, n - 2, PA10_AXES + 1, &rec) != RECORD_VALUES ||
            !cycle_number(rec.v[0], &c) || (t->have_last && c <= t->last_c) ||
            t->count >= QUEUE_CAP)
            return false;
        srec_t *r = &t->q[(t->head + t->count) % QUEUE_CAP];
        r->c = c;
        memcpy(r->v, rec.v + 1, sizeof r->v);
        t->count++;
        t->last_c = c;
        t->have_last = true;
        return true;
    }
    if (n >= 4 && memcmp(line, "fin ", 4) == 0) {
        record_t rec;
        uint64_t c;
        if (t->input_ended || record_parse(line + 4, n - 4, 1, &rec) != RECORD_VALUES ||
            !cycle_number(rec.v[0], &c) || (t->have_last && c <= t->last_c))
            return false;
        t->input_ended = true;
        t->end_c = c;
        return true;
    }
    if (n == 5 && memcmp(line, "abort", 5) == 0) {
        slog("stream aborted by the client after %llu records", (unsigned long long)t->applied);
        command_zero(s);
        reply(s, t->owner, "ok aborted");
        stream_clear(s);
        return true;
    }
    return false;
}

static void close_conn(server_t *s, int ci);

/* Move queued lines of the streaming client into the record queue while there is room. */
static void stream_pull(server_t *s)
{
    stream_t *t = &s->st;
    if (t->owner < 0)
        return;
    conn_t *c = &s->conn[t->owner];
    size_t pos = 0;
    while (t->owner >= 0 && t->count < QUEUE_CAP) {
        char *nl = memchr(c->in + pos, '\n', c->in_len - pos);
        if (!nl)
            break;
        size_t n = (size_t)(nl - (c->in + pos));
        if (!stream_line(s, c->in + pos, n)) {
            stream_fail(s, PA10_EPROTO, "malformed stream line from the client");
            return;
        }
        pos += n + 1;
    }
    memmove(c->in, c->in + pos, c->in_len - pos);
    c->in_len -= pos;
}

/* Before the cycle: apply the record that is due. */
static void stream_before(server_t *s)
{
    stream_t *t = &s->st;
    t->applied_now = false;
    if (t->owner < 0)
        return;
    stream_pull(s);
    if (t->owner < 0)
        return;
    pa10_state_t state = pa10_get_state(&s->arm);
    if (state != PA10_STATE_ACTIVE) {
        char msg[128];
        if (state == PA10_STATE_FAULT) {
            pa10_fault_info_t f;
            pa10_get_fault(&s->arm, &f);
            strbuf_t b;
            sb_init(&b);
            ctl_out_fault(&b, &f);
            snprintf(msg, sizeof msg, "the arm is in fault: %s", b.p);
            sb_free(&b);
            stream_fail(s, PA10_EFAULT, msg);
        } else {
            snprintf(msg, sizeof msg, "the arm left 'active' (now '%s')", pa10_state_name(state));
            stream_fail(s, PA10_ESTATE, msg);
        }
        return;
    }
    if (!t->playing) {
        bool enough = t->count >= PREFILL_RECORDS || t->input_ended ||
                      (t->count > 0 &&
                       (double)(t->q[(t->head + t->count - 1) % QUEUE_CAP].c - t->q[t->head].c) >=
                           PREFILL_S * s->rate);
        if (!enough)
            return;
        t->playing = true;
        t->n = 0;
        /* the first record's cycle is the stream's time zero */
        t->shift = 0;
        if (t->count)
            t->shift = 0 - t->q[t->head].c; /* wraps: due = n - shift = n + c0 */
    }
    if (t->stopping)
        return;
    uint64_t due = t->n - t->shift;
    if (t->count) {
        srec_t *r = &t->q[t->head];
        if (r->c <= due) {
            if (r->c < due) {
                t->late += due - r->c;
                t->shift += due - r->c;
            }
            int rc = pa10_set_velocity(&s->arm, r->v);
            if (rc)
                slog("set_velocity: %s", pa10_strerror(rc));
            t->head = (t->head + 1) % QUEUE_CAP;
            t->count--;
            t->applied++;
            t->applied_now = true;
        }
    } else if (t->input_ended && due >= t->end_c) {
        command_zero(s);
        t->stopping = true;
        t->stop_cycles = 0;
    }
}

/* After the cycle: angle records back, and the end of a stream. */
static void stream_after(server_t *s)
{
    stream_t *t = &s->st;
    if (t->owner < 0 || !t->playing)
        return;
    if (!t->stopping) {
        bool emit = t->every ? (t->n % t->every == 0) : t->applied_now;
        if (emit) {
            double th[PA10_AXES];
            pa10_get_angles(&s->arm, th);
            strbuf_t b;
            sb_init(&b);
            ctl_out_vector(&b, th, t->deg);
            if (s->conn[t->owner].out.len + b.len + 4 > OUT_MAX)
                s->conn[t->owner].dropped++;
            else
                reply(s, t->owner, "d %s", b.p);
            sb_free(&b);
        }
        t->n++;
        return;
    }
    t->stop_cycles++;
    pa10_feedback_t fb;
    pa10_get_feedback(&s->arm, &fb);
    bool still = true;
    for (int i = 0; i < PA10_AXES; i++)
        if (fabs(fb.speed[i]) > STOP_SPEED)
            still = false;
    if ((still && t->stop_cycles >= 2) || (double)t->stop_cycles >= STOP_MAX_S * s->rate) {
        conn_t *c = &s->conn[t->owner];
        reply(s, t->owner, "ok applied=%llu late=%llu dropped=%lu",
              (unsigned long long)t->applied, (unsigned long long)t->late, c->dropped);
        slog("stream done: %llu records, %llu cycles late", (unsigned long long)t->applied,
             (unsigned long long)t->late);
        stream_clear(s);
    }
}

/* ---- requests from clients --------------------------------------------- */

static int split(char *line, char **tok, int max)
{
    int n = 0;
    char *save = NULL;
    for (char *p = strtok_r(line, " ", &save); p && n < max; p = strtok_r(NULL, " ", &save))
        tok[n++] = p;
    return n;
}

static bool has_word(char **tok, int ntok, const char *w)
{
    for (int i = 1; i < ntok; i++)
        if (strcmp(tok[i], w) == 0)
            return true;
    return false;
}

static void handle_line(server_t *s, int ci, char *line)
{
    char *tok[12];
    int ntok = split(line, tok, 12);
    if (ntok == 0)
        return;
    const char *cmd = tok[0];
    int rc;
    /* every request has a fixed number of words */
    static const struct {
        const char *name;
        int min, max;
    } words[] = {
        {"ping", 1, 1},     {"status", 1, 3},   {"angles", 1, 2},    {"limits", 1, 3},
        {"on", 1, 1},       {"move-here", 1, 1}, {"flag", 2, 2},     {"reset", 1, 1},
        {"init", 1, 1},     {"off", 1, 1},      {"end", 1, 1},       {"move-to", 8, 8},
        {"brake-release", 2, 2}, {"stream", 1, 3},  {"config", 1, 1},
    };
    bool known = false;
    for (size_t i = 0; i < sizeof words / sizeof words[0]; i++)
        if (strcmp(cmd, words[i].name) == 0 && ntok >= words[i].min && ntok <= words[i].max)
            known = true;
    if (!known || ntok == 12) {
        reply(s, ci, "err %d unknown or malformed request '%.40s'", PA10_EINVAL, cmd);
        return;
    }
    if (strcmp(cmd, "ping") == 0) {
        reply(s, ci, "ok %ld", (long)getpid());
    } else if (strcmp(cmd, "config") == 0) {
        /* the settings this session was started with */
        for (unsigned i = 0; i < pa10_config_key_count(); i++) {
            char name[64], value[PA10_CONFIG_PATH_MAX + 8], origin[PA10_CONFIG_PATH_MAX + 32];
            pa10_config_describe(&s->o->cfg, i, name, sizeof name, value, sizeof value, origin,
                                 sizeof origin);
            ctl_config_origin(s->o, i, origin, sizeof origin);
            ctl_sanitize(value);
            ctl_sanitize(origin);
            reply(s, ci, "d %s\t%s\t%s", name, value, origin);
        }
        reply(s, ci, "ok");
    } else if (strcmp(cmd, "status") == 0 || strcmp(cmd, "angles") == 0 ||
               strcmp(cmd, "limits") == 0) {
        bool json = has_word(tok, ntok, "json"), deg = has_word(tok, ntok, "deg");
        strbuf_t b;
        sb_init(&b);
        if (cmd[0] == 's') {
            ctl_status_t st;
            snapshot(s, &st);
            ctl_out_status(&b, &st, json, deg);
        } else if (cmd[0] == 'a') {
            double th[PA10_AXES];
            pa10_get_angles(&s->arm, th);
            ctl_out_vector(&b, th, deg);
        } else {
            pa10_options_t po;
            pa10_get_options(&s->arm, &po);
            ctl_out_limits(&b, &po.joints, s->o->speed_scale, json, deg);
        }
        reply_text(s, ci, &b);
        sb_free(&b);
        reply(s, ci, "ok");
    } else if (strcmp(cmd, "on") == 0 || strcmp(cmd, "move-here") == 0) {
        rc = cmd[0] == 'o' ? pa10_on(&s->arm) : pa10_move_here(&s->arm);
        if (rc)
            reply_err(s, ci, rc, cmd);
        else
            reply(s, ci, "ok");
    } else if (strcmp(cmd, "flag") == 0) {
        unsigned long f;
        if (ctl_parse_ulong(tok[1], 0, 2, &f) != 0) {
            reply(s, ci, "err %d flag: want 1 (interrupt), 0 or 2 (resume)", PA10_EINVAL);
            return;
        }
        rc = pa10_set_flg(&s->arm, (int)f);
        if (rc)
            reply_err(s, ci, rc, "flag");
        else
            reply(s, ci, "ok");
    } else if (strcmp(cmd, "reset") == 0) {
        start_request(s, ci, PA10_OP_RESET, NULL);
    } else if (strcmp(cmd, "init") == 0) {
        start_request(s, ci, PA10_OP_INIT, NULL);
    } else if (strcmp(cmd, "off") == 0) {
        start_request(s, ci, PA10_OP_OFF, NULL);
    } else if (strcmp(cmd, "end") == 0) {
        start_request(s, ci, PA10_OP_END, NULL);
    } else if (strcmp(cmd, "move-to") == 0) {
        double th[PA10_AXES];
        for (int i = 0; i < PA10_AXES; i++) {
            const char *why;
            if (ctl_parse_double(tok[1 + i], &th[i], &why) != 0) {
                reply(s, ci, "err %d move-to: %s", PA10_EINVAL, why);
                return;
            }
        }
        start_request(s, ci, PA10_OP_MOVE_TO, th);
    } else if (strcmp(cmd, "brake-release") == 0) {
        unsigned long v = 0;
        if (ctl_parse_ulong(tok[1], 0, 0xFFFFFFFFul, &v) != 0)
            v = 0;
        rc = pa10_brake_release(&s->arm, (uint32_t)v);
        if (rc) {
            reply_err(s, ci, rc, "brake-release");
        } else {
            slog("BRAKES RELEASED (T mode): the arm can fall");
            reply(s, ci, "ok");
        }
    } else if (strcmp(cmd, "stream") == 0) {
        stream_begin(s, ci, tok, ntok);
    } else {
        reply(s, ci, "err %d unknown or malformed request '%s'", PA10_EINVAL, cmd);
    }
}

/* ---- connections ------------------------------------------------------- */

static void close_conn(server_t *s, int ci)
{
    conn_t *c = &s->conn[ci];
    if (c->fd < 0)
        return;
    if (s->st.owner == ci) {
        slog("streaming client gone: no more setpoints (the setpoint watchdog holds the arm)");
        stream_clear(s);
    }
    s->req_waiters &= ~(1u << ci);
    close(c->fd);
    c->fd = -1;
    c->in_len = 0;
    c->closing = false;
    sb_free(&c->out);
}

static void accept_conns(server_t *s)
{
    for (;;) {
        int fd = accept4(s->listen_fd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0)
            return;
        struct ucred cr;
        socklen_t len = sizeof cr;
        if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cr, &len) != 0 || cr.uid != getuid()) {
            close(fd);
            continue;
        }
        int ci = -1;
        for (int i = 0; i < MAX_CONNS; i++)
            if (s->conn[i].fd < 0) {
                ci = i;
                break;
            }
        if (ci < 0) {
            static const char busy[] = "err -17 too many clients\n";
            if (send(fd, busy, sizeof busy - 1, MSG_NOSIGNAL) < 0) {
                /* nothing more to tell it */
            }
            close(fd);
            continue;
        }
        s->conn[ci].fd = fd;
        s->conn[ci].in_len = 0;
        s->conn[ci].dropped = 0;
        s->conn[ci].closing = false;
        sb_init(&s->conn[ci].out);
    }
}

static void read_conn(server_t *s, int ci)
{
    conn_t *c = &s->conn[ci];
    if (c->closing) {
        char sink[512];
        if (recv(c->fd, sink, sizeof sink, 0) == 0)
            close_conn(s, ci);
        return;
    }
    if (c->in_len == sizeof c->in)
        return; /* no room: the queue drains it first */
    ssize_t r = recv(c->fd, c->in + c->in_len, sizeof c->in - c->in_len, 0);
    if (r == 0 || (r < 0 && errno != EAGAIN && errno != EINTR)) {
        close_conn(s, ci);
        return;
    }
    if (r < 0)
        return;
    c->in_len += (size_t)r;
    if (s->st.owner == ci) {
        stream_pull(s);
        return;
    }
    size_t pos = 0;
    for (;;) {
        char *nl = memchr(c->in + pos, '\n', c->in_len - pos);
        if (!nl)
            break;
        *nl = '\0';
        handle_line(s, ci, c->in + pos);
        pos = (size_t)(nl - c->in) + 1;
        if (c->fd < 0 || c->closing)
            return;
        if (s->st.owner == ci) {
            /* the rest of the buffer is stream records */
            memmove(c->in, c->in + pos, c->in_len - pos);
            c->in_len -= pos;
            stream_pull(s);
            return;
        }
    }
    memmove(c->in, c->in + pos, c->in_len - pos);
    c->in_len -= pos;
    if (c->in_len == sizeof c->in) {
        reply(s, ci, "err %d request line too long", PA10_ELONG);
        c->in_len = 0;
    }
}

static void write_conn(server_t *s, int ci)
{
    conn_t *c = &s->conn[ci];
    if (!c->out.len)
        return;
    ssize_t w = send(c->fd, c->out.p, c->out.len, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (w > 0)
        sb_consume(&c->out, (size_t)w);
    else if (w < 0 && errno != EAGAIN && errno != EINTR)
        close_conn(s, ci);
    if (c->fd >= 0 && c->closing && !c->out.len)
        close_conn(s, ci);
}

/* Non-blocking: accept, read, handle, write. */
static void poll_io(server_t *s)
{
    struct pollfd pfd[1 + MAX_CONNS];
    int who[1 + MAX_CONNS];
    int n = 0;
    pfd[n].fd = s->listen_fd;
    pfd[n].events = POLLIN;
    who[n++] = -1;
    for (int i = 0; i < MAX_CONNS; i++) {
        conn_t *c = &s->conn[i];
        if (c->fd < 0)
            continue;
        short ev = 0;
        bool queue_full = s->st.owner == i && s->st.count >= QUEUE_CAP;
        if (c->in_len < sizeof c->in && !queue_full && c->out.len < OUT_MAX / 2)
            ev |= POLLIN;
        if (c->out.len)
            ev |= POLLOUT;
        pfd[n].fd = c->fd;
        pfd[n].events = ev;
        who[n++] = i;
    }
    if (poll(pfd, (nfds_t)n, 0) <= 0)
        return;
    for (int k = 1; k < n; k++) {
        int ci = who[k];
        if (s->conn[ci].fd != pfd[k].fd)
            continue;
        if ((pfd[k].revents & (POLLHUP | POLLERR)) && s->st.owner == ci) {
            /* the streaming client is gone: what it sent but we did not
             * read yet is not played */
            close_conn(s, ci);
            continue;
        }
        if (pfd[k].revents & (POLLIN | POLLHUP | POLLERR))
            read_conn(s, ci);
        if (s->conn[ci].fd == pfd[k].fd && (pfd[k].revents & POLLOUT))
            write_conn(s, ci);
    }
    if (pfd[0].revents & POLLIN)
        accept_conns(s);
}

/* Last words: blocking writes of what is queued, bounded to one second. */
static void flush_all(server_t *s)
{
    double end = ctl_now() + 1.0;
    for (int i = 0; i < MAX_CONNS; i++) {
        conn_t *c = &s->conn[i];
        while (c->fd >= 0 && c->out.len && ctl_now() < end) {
            struct pollfd p = {.fd = c->fd, .events = POLLOUT};
            if (poll(&p, 1, 50) > 0)
                write_conn(s, i);
        }
        if (c->fd >= 0)
            close_conn(s, i);
    }
}

/* ---- start-up and shutdown --------------------------------------------- */

static void ready_msg(server_t *s, const char *msg)
{
    if (s->ready_fd < 0)
        return;
    if (ctl_write_all(s->ready_fd, msg, strlen(msg)) != 0) {
        /* the starting client went away: carry on */
    }
    close(s->ready_fd);
    s->ready_fd = -1;
}

static int startup_fail(server_t *s, int code, const char *msg)
{
    ctl_err("%s", msg);
    char line[600];
    snprintf(line, sizeof line, "err %d %s\n", code, msg);
    ready_msg(s, line);
    return CTL_EXIT_FAIL;
}

static int listen_socket(server_t *s, char *err, size_t cap)
{
    struct sockaddr_un sa;
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    memcpy(sa.sun_path, s->paths.sock, strlen(s->paths.sock) + 1);
    unlink(s->paths.sock); /* a stale socket: we hold the device lock */
    int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd < 0) {
        snprintf(err, cap, "socket: %s", strerror(errno));
        return -1;
    }
    mode_t old = umask(0177);
    int rc = bind(fd, (struct sockaddr *)&sa, sizeof sa);
    umask(old);
    if (rc != 0 || chmod(s->paths.sock, 0600) != 0 || listen(fd, MAX_CONNS) != 0) {
        snprintf(err, cap, "%s: %s", s->paths.sock, strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

static int serve_setup(server_t *s)
{
    char err[512];
    if (ctl_paths_get(s->o->runtime_dir, s->o->device, true, &s->paths, err, sizeof err) != 0)
        return startup_fail(s, PA10_EIO, err);
    s->lock_fd = ctl_lock_device(&s->paths, s->o->device, err, sizeof err);
    if (s->lock_fd < 0)
        return startup_fail(s, s->lock_fd == -2 ? PA10_EBUSY : PA10_EIO, err);

    pa10_options_t po;
    int rc = ctl_arm_options(s->o, &po, err, sizeof err);
    if (rc)
        return startup_fail(s, rc, err);
    /* the device with the [udp]/[serial] keys of the configuration */
    rc = pa10_open_opts(&s->arm, s->o->uri, &po);
    if (rc) {
        char m[300];
        snprintf(err, sizeof err, "cannot open %s: %s", s->o->uri,
                 ctl_pa10_msg(&s->arm, rc, m, sizeof m));
        return startup_fail(s, rc, err);
    }
    s->arm_open = true;
    if (ctl_realtime(s->o->priority, err, sizeof err) != 0)
        slog("%s", err);
    pa10_get_options(&s->arm, &po);
    s->rate = po.rate;
    s->timeout = po.setpoint_timeout;

    if (s->o->trace) {
        /* as the status shows it: absolute (the session moves to "/") */
        if (s->o->trace[0] != '/' && getcwd(s->trace_path, sizeof s->trace_path) &&
            strlen(s->trace_path) + strlen(s->o->trace) + 2 <= sizeof s->trace_path) {
            strcat(s->trace_path, "/");
            strcat(s->trace_path, s->o->trace);
        } else {
            snprintf(s->trace_path, sizeof s->trace_path, "%s", s->o->trace);
        }
        rc = ctl_trace_open(&s->trace, &s->arm, s->o->trace);
        if (rc) {
            snprintf(err, sizeof err, "--trace %s: %s", s->o->trace, strerror(-rc));
            return startup_fail(s, PA10_EIO, err);
        }
    }
    s->listen_fd = listen_socket(s, err, sizeof err);
    if (s->listen_fd < 0)
        return startup_fail(s, PA10_EIO, err);
    /* modbus gateway */
    if (ctl_modbus_start(&s->gw, &s->o->cfg.v, s->timeout, err, sizeof err) != 0)
        return startup_fail(s, PA10_EIO, err);
    if (s->gw)
        slog("Modbus gateway: %s%s", ctl_modbus_where(s->gw),
             s->o->cfg.v.modbus_motion != 0 ? ", motion allowed" : ", read and commands only");
    /* A background session read its files and opened its trace in the
     * client's directory; now it leaves it. */
    if (s->o->ready_fd >= 0 && chdir("/") != 0) {
        /* stays where it is */
    }
    return CTL_EXIT_OK;
}

static void serve_teardown(server_t *s)
{
    ctl_modbus_stop(s->gw); /* modbus gateway */
    s->gw = NULL;
    if (s->listen_fd >= 0) {
        unlink(s->paths.sock);
        close(s->listen_fd);
        s->listen_fd = -1;
    }
    if (s->arm_open) {
        if (pa10_get_state(&s->arm) != PA10_STATE_ENDED &&
            pa10_get_state(&s->arm) != PA10_STATE_CLOSED)
            slog("closing the link without end: the cabinet's watchdog brakes the arm");
        ctl_trace_close(&s->trace, &s->arm);
        pa10_close(&s->arm);
        s->arm_open = false;
    }
    if (s->lock_fd >= 0) {
        close(s->lock_fd); /* releases the device lock */
        s->lock_fd = -1;
    }
}

/* A signal: end the arm cleanly (bounded), then exit. */
static void begin_end(server_t *s, int sig)
{
    s->ending = true;
    s->signo = sig;
    slog("signal %d: ending", sig);
    if (s->req_pending && s->req_op == PA10_OP_END)
        return;
    if (s->req_pending) {
        char why[64];
        snprintf(why, sizeof why, "the session is ending (signal %d)", sig);
        reply_waiters(s, PA10_ECANCELED, why);
    }
    if (s->st.owner >= 0)
        stream_fail(s, PA10_ECANCELED, "the session is ending");
    int rc = pa10_request(&s->arm, PA10_OP_END, NULL);
    if (rc) {
        s->quit = true;
        return;
    }
    s->req_pending = true;
    s->req_waiters = 0;
    s->req_op = PA10_OP_END;
    s->req_modbus = false; /* modbus gateway */
}

int ctl_serve(const ctl_opts_t *o)
{
    server_t *s = calloc(1, sizeof *s);
    if (!s) {
        ctl_err("out of memory");
        return CTL_EXIT_FAIL;
    }
    s->o = o;
    s->lock_fd = s->listen_fd = -1;
    s->ready_fd = o->ready_fd;
    s->t0 = ctl_now();
    for (int i = 0; i < MAX_CONNS; i++)
        s->conn[i].fd = -1;
    stream_clear(s);

    ctl_catch_signals();
    int ex = serve_setup(s);
    if (ex != CTL_EXIT_OK) {
        serve_teardown(s);
        free(s);
        return ex;
    }
    slog("session for %s on %s: %g Hz, setpoint timeout %g s, speed scale %g, priority %d",
         o->device, s->paths.sock, s->rate, s->timeout, o->speed_scale, o->priority);
    if (strcmp(o->uri, o->device) != 0)
        slog("device opened as %s (options from the configuration)", o->uri);
    for (unsigned f = 0; f < o->cfg.nfiles; f++)
        slog("configuration file %s", o->cfg.files[f]);
    ready_msg(s, "ok\n");

    double end_deadline = 0.0;
    int last_rc = 0;
    while (!s->quit) {
        if (ctl_signal && !s->ending) {
            begin_end(s, (int)ctl_signal);
            end_deadline = ctl_now() + 5.0;
        }
        if (s->ending && ctl_now() > end_deadline) {
            slog("end did not finish in time");
            break;
        }
        stream_before(s);
        int rc = pa10_cycle(&s->arm);
        if (rc != last_rc && rc != 0) {
            char m[300];
            slog("cycle: %s", ctl_pa10_msg(&s->arm, rc, m, sizeof m));
        }
        last_rc = rc;
        if (rc == PA10_ESTATE || rc == PA10_EINVAL)
            break; /* the handle is closed: nothing more to run */
        stream_after(s);
        check_request(s);
        /* modbus gateway: one mailbox exchange per cycle */
        ctl_modbus_cycle(s->gw, &(ctl_mb_host_t){&s->arm, s->req_pending, s->req_op,
                                                 s->st.owner >= 0, modbus_request, s});
        ctl_trace_tick(&s->trace);
        poll_io(s);
    }
    slog("session ends (%s)", pa10_state_name(pa10_get_state(&s->arm)));
    serve_teardown(s);
    flush_all(s);
    int signo = s->signo;
    free(s);
    return signo ? 128 + signo : CTL_EXIT_OK;
}

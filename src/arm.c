/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 arm: the host state machine, the service calls, the per-cycle
 * exchange and its supervision. Free of drivers: it talks to a transport
 * only through its ops table and keeps time only through a pa10_clock_t.
 * docs/api.md and docs/architecture.md describe the contract implemented
 * here.
 *
 * The per-axis loops of one C exchange carry `#pragma GCC unroll 7` (GCC
 * and Clang): they run every cycle, and unrolled each axis has its own
 * constant offsets and no loop counter.
 */
#include <pa10/pa10.h>

#include "units.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#define ARM_MAGIC 0x50413130u /* "PA10" */

/*
 * Phases of a service request; a request is a short script of them
 * (pa10_request_t.script), run by request_step through the phase table.
 */
enum phase {
    PH_DECEL = 0,     /* velocity 0 until every command count is 0, then hold */
    PH_BRAKE_DWELL,   /* 0x0003 (servo on, brake on, speed 0) for brake_dwell */
    PH_SERVO_OFF,     /* servo-off word for servo_off_dwell */
    PH_END_CMD,       /* E */
    PH_REOPEN,        /* reopen a closed link */
    PH_ALARM_CLEAR,   /* one A per used axis */
    PH_START,         /* S */
    PH_SERVO_ON,      /* 0x0003 for servo_on_dwell, reading the angles */
    PH_MOVE_HERE,     /* capture the hold target: HOLD */
    PH_TRAJ,          /* synchronised trajectory to req.target */
    PH_SETTLE,        /* hold until within SETTLE_TOL of the target, or SETTLE_MAX s */
    PH_WAIT_HOLD,     /* until the hold target is captured */
    PH_CLOSE,         /* close the link: ENDED */
    PH_MONITOR,       /* enter MONITOR */
    PH_BRAKE_FREE,    /* T: BRAKE_RELEASE */
    PH_COUNT
};

#define TRAJ_ACCEL_FRACTION 0.8
#define SETTLE_TOL 0.0005 /* rad */
#define SETTLE_MAX 0.25   /* s */

static const double zero[PA10_AXES]; /* a velocity vector of zeros */

/* The transport storage is cast to each driver's state struct. */
_Static_assert(_Alignof(pa10_t) >= _Alignof(max_align_t), "the handle is aligned for any type");
_Static_assert(offsetof(pa10_t, transport) % _Alignof(max_align_t) == 0,
               "the transport storage is aligned for any driver state");
_Static_assert(PH_COUNT <= 255, "a phase fits the script's bytes");

static bool valid(const pa10_t *a)
{
    return a && a->magic == ARM_MAGIC;
}

/* ---- options -------------------------------------------------------------- */

int pa10_options_default(pa10_options_t *o)
{
    if (!o)
        return PA10_EINVAL;
    memset(o, 0, sizeof *o);
    o->rate = 1000.0;
    o->force_rate = false;
    o->pacing = true;
    o->reply_deadline = 0.8;
    o->missed_replies = 2;
    o->setpoint_timeout = 0.1;
    o->init_speed = 0.25;
    o->brake_dwell = 0.1;
    o->servo_on_dwell = 0.1;
    o->servo_off_dwell = 0.1;
    o->hold_gain = 10.0;
    o->hold_speed = 0.05;
    o->servo_off_word = PA10_WORD_SERVO_OFF;
    o->trailer_word = 0x0000;
    o->axis_base = 1;
    pa10_joints_default(&o->joints, PA10_VARIANT_7C);
    pa10_limit_params_default(&o->limits, 1.0 / o->rate);
    for (int i = 0; i < PA10_AXES; i++)
        o->sign[i] = 1;
    return PA10_OK;
}

static bool finite_in(double v, double lo, double hi)
{
    return isfinite(v) && v >= lo && v <= hi;
}

static int check_options(const pa10_options_t *o)
{
    if (!isfinite(o->rate) || o->rate <= 0.0)
        return PA10_ERATE;
    if (!finite_in(o->reply_deadline, 0.01, 1.0) || o->missed_replies < 1 ||
        o->missed_replies > 1000)
        return PA10_ERANGE;
    if (!finite_in(o->setpoint_timeout, 1.0 / o->rate, 3600.0))
        return PA10_ERANGE;
    if (!finite_in(o->init_speed, 1e-6, 1.0) || !finite_in(o->hold_speed, 1e-6, 1.0) ||
        !finite_in(o->hold_gain, 1e-6, 1e4))
        return PA10_ERANGE;
    if (!finite_in(o->brake_dwell, 0.0, 60.0) || !finite_in(o->servo_on_dwell, 0.0, 60.0) ||
        !finite_in(o->servo_off_dwell, 0.0, 60.0))
        return PA10_ERANGE;
    if ((o->servo_off_word & PA10_CW_SERVO) || !(o->servo_off_word & PA10_CW_BRAKE))
        return PA10_ERANGE; /* a servo-off word must switch the servo off and brake */
    if (o->axis_base > 1)
        return PA10_ERANGE;
    int rc = pa10_joints_validate(&o->joints);
    if (rc)
        return rc;
    pa10_limit_params_t lp = o->limits;
    lp.period = 1.0 / o->rate;
    if (pa10_limit_params_validate(&lp))
        return PA10_ERANGE;
    for (int i = 0; i < PA10_AXES; i++) {
        if (o->sign[i] != 1 && o->sign[i] != -1)
            return PA10_ERANGE;
        if (!finite_in(o->offset[i], -6.283185307179586, 6.283185307179586))
            return PA10_ERANGE;
        /* the standby posture is in the user's frame; check it in the cabinet's */
        double c = o->sign[i] * o->standby[i] + o->offset[i];
        if (!isfinite(o->standby[i]) || fabs(c) > o->joints.joint[i].soft_limit)
            return PA10_ERANGE;
    }
    return PA10_OK;
}

/* ---- small helpers ------------------------------------------------------- */

static uint64_t now(const pa10_t *a)
{
    return a->clock.now(a->clock.ctx);
}

static double secs(uint64_t ns)
{
    return (double)ns * 1e-9;
}

static uint64_t to_ns(double s)
{
    return s <= 0.0 ? 0 : (uint64_t)(s * 1e9 + 0.5);
}

static bool used(const pa10_t *a, int i)
{
    return a->opt.joints.joint[i].used;
}

static void set_detail(pa10_t *a, const char *s)
{
    size_t n = strlen(s);
    if (n >= sizeof a->detail)
        n = sizeof a->detail - 1;
    memcpy(a->detail, s, n);
    a->detail[n] = '\0';
}

/* The success window: the last 100 exchanges, one bit each, and the count
 * of its set bits, kept as bits enter and leave. */
static void window_push(pa10_t *a, bool ok)
{
    unsigned pos = a->window_pos;
    uint64_t bit = (uint64_t)1 << (pos % 64);
    uint64_t *w = &a->window[pos / 64];
    if (a->window_len == 100 && (*w & bit))
        a->window_good--; /* the oldest exchange leaves the window */
    else if (a->window_len < 100)
        a->window_len++;
    if (ok) {
        *w |= bit;
        a->window_good++;
    } else {
        *w &= ~bit;
    }
    a->window_pos = pos + 1 < 100 ? pos + 1 : 0;
    /* link.success_rate is computed when it is read (pa10_get_link_stats) */
}

/* ---- entering FAULT -------------------------------------------------------- */

static int send_short(pa10_t *a, char cmd);

/* ---- host states ----------------------------------------------------------- */

/* What entering a state clears (docs/architecture.md has the table). */
enum entry_action {
    CLEAR_SETPOINT = 1u << 0, /* a stored velocity setpoint is never applied after */
    CLEAR_HOLD = 1u << 1,     /* no hold target: the next hold captures a fresh one */
    CLEAR_FAULT = 1u << 2,    /* the fault report goes back to "none" */
    CLEAR_COMMAND = 1u << 3   /* the last command (the limit checker's prev) is 0 */
};

static const uint8_t entry_actions[] = {
    [PA10_STATE_CLOSED] = 0,
    [PA10_STATE_OPEN] = CLEAR_SETPOINT | CLEAR_HOLD,
    [PA10_STATE_HOLD] = CLEAR_SETPOINT | CLEAR_FAULT,
    [PA10_STATE_ACTIVE] = CLEAR_SETPOINT,
    [PA10_STATE_MONITOR] = CLEAR_SETPOINT | CLEAR_HOLD | CLEAR_FAULT,
    [PA10_STATE_BRAKE_RELEASE] = CLEAR_SETPOINT | CLEAR_HOLD,
    [PA10_STATE_FAULT] = CLEAR_SETPOINT | CLEAR_HOLD | CLEAR_COMMAND,
    [PA10_STATE_ENDED] = CLEAR_SETPOINT | CLEAR_HOLD,
};

static void clear_fault_report(pa10_t *a)
{
    memset(&a->fault, 0, sizeof a->fault);
    a->fault.axis = -1;
}

/* The only place that assigns the host state; runs the state's entry actions. */
static void set_state(pa10_t *a, pa10_state_t s)
{
    unsigned act = entry_actions[s];
    a->state = s;
    if (act & CLEAR_SETPOINT)
        a->sp_valid = false;
    if (act & CLEAR_HOLD)
        a->holding = false;
    if (act & CLEAR_FAULT)
        clear_fault_report(a);
    if (act & CLEAR_COMMAND)
        memset(a->cmd, 0, sizeof a->cmd);
}

static void enter_fault(pa10_t *a, pa10_fault_kind_t kind, int axis, unsigned code)
{
    a->fault.kind = kind;
    a->fault.axis = axis;
    a->fault.code = code;
    a->fault.cycle = a->fb.cycle;
    set_state(a, PA10_STATE_FAULT);
    if (a->req.op != PA10_OP_NONE && a->req.op != PA10_OP_END) {
        a->req.result = PA10_EFAULT;
        a->req.op = PA10_OP_NONE;
    }
    /* Stop the cabinet now: E brakes and leaves control mode. On a lost
     * link the cabinet's own watchdog does it. */
    if (a->control_mode && kind != PA10_FAULT_LINK_LOST && kind != PA10_FAULT_IO)
        (void)send_short(a, PA10_CMD_END);
    a->control_mode = false;
}

/* ---- one exchange ----------------------------------------------------------- */

/*
 * A reply with another number than the one just sent is late when it
 * answers one of the last four exchanges and that exchange went without
 * its reply; anything else is out of sequence. (Only the last four misses
 * are remembered, and a number comes round again every 128 exchanges: an
 * old miss must not make a stray number look late.)
 */
static bool recently_missed(const pa10_t *a, uint8_t seq, uint8_t cur)
{
    unsigned back = (cur + 128u - seq) & PA10_SEQ_MAX;
    if (back == 0 || back > 4)
        return false;
    unsigned n = a->missed_count < 4 ? a->missed_count : 4;
    for (unsigned i = 0; i < n; i++)
        if (a->missed_seq[i] == seq)
            return true;
    return false;
}

static void io_error(pa10_t *a, int rc)
{
    a->os_error = a->ops->os_error ? a->ops->os_error(a->tstate) : 0;
    if (rc == PA10_ECLOSED)
        set_detail(a, "the peer closed the link");
    else
        set_detail(a, "transport I/O error");
}

/*
 * Consecutive missing replies that mean the link is lost: as many cycles as
 * fill limits.link_timeout at the configured rate (the cabinet goes on
 * executing the host's commands that long; docs/limits.md), and never fewer
 * than missed_replies.
 */
static uint64_t lost_after(const pa10_t *a)
{
    double n = ceil(a->opt.limits.link_timeout * a->opt.rate - 1e-9);
    uint64_t c = !(n >= 1.0) ? 1 : n > 1e6 ? 1000000 : (uint64_t)n; /* NaN: 1 */
    return c > a->opt.missed_replies ? c : a->opt.missed_replies;
}

/*
 * Send one payload and wait for its reply until the reply deadline.
 * Returns 0 (reply decoded into *rep for 'C'), PA10_ETIMEDOUT (missing),
 * PA10_ELINK (missing, and too many in a row), PA10_EIO/PA10_ECLOSED.
 */
static int exchange(pa10_t *a, const uint8_t *out, size_t n, pa10_reply_c_t *rep)
{
    const char cmd = (char)out[1];
    const uint8_t seq = out[0];
    uint64_t t_send = now(a);

    if (a->trace_fn)
        a->trace_fn(a->trace_ctx, '>', t_send, out, n);
    int rc = a->ops->send(a->tstate, out, n);
    a->seq = (uint8_t)((a->seq + 1) & PA10_SEQ_MAX);
    a->link.exchanges++;
    if (cmd == PA10_CMD_CONTROL)
        a->link.cycles++;
    if (rc < 0) {
        io_error(a, rc);
        return rc;
    }

    uint64_t deadline = t_send + a->reply_ns;
    for (;;) {
        uint8_t buf[PA10_LEN_MAX + 3];
        int r = a->ops->recv(a->tstate, buf, sizeof buf, deadline);
        if (r == PA10_ETIMEDOUT)
            break;
        if (r == PA10_EPROTO || r == PA10_ENOSPC) {
            a->link.malformed++;
            continue;
        }
        if (r < 0) {
            io_error(a, r);
            return r;
        }
        uint64_t t_recv = now(a);
        size_t len = (size_t)r;
        if (a->trace_fn)
            a->trace_fn(a->trace_ctx, '<', t_recv, buf, len);
        if (len >= 1 && buf[0] != seq) {
            if (recently_missed(a, buf[0], seq))
                a->link.late++;
            else
                a->link.out_of_seq++;
            continue;
        }
        int d = cmd == PA10_CMD_CONTROL ? pa10_decode_c_reply(buf, len, seq, rep)
                                        : pa10_decode_short_reply(buf, len, seq, cmd);
        if (d < 0) {
            a->link.malformed++;
            continue;
        }
        a->link.replies++;
        a->link.consecutive_missing = 0;
        uint64_t rtt = t_recv - t_send;
        a->link.last_rtt_ns = rtt;
        if (rtt > a->link.worst_rtt_ns)
            a->link.worst_rtt_ns = rtt;
        window_push(a, true);
        return PA10_OK;
    }
    a->link.lost++;
    a->link.consecutive_missing++;
    a->missed_seq[a->missed_count % 4] = seq;
    a->missed_count++;
    window_push(a, false);
    if (a->link.consecutive_missing >= lost_after(a))
        return PA10_ELINK;
    return PA10_ETIMEDOUT;
}

/* One exchange of a two-byte command (S, E, T). */
static int send_short(pa10_t *a, char cmd)
{
    uint8_t out[PA10_LEN_SHORT];
    pa10_encode_short(out, sizeof out, a->seq, cmd);
    return exchange(a, out, sizeof out, NULL);
}

/* An exchange failed for good: too many missing replies, or the transport. */
static int link_failed(pa10_t *a, int rc)
{
    if (rc == PA10_ELINK) {
        set_detail(a, "no reply from the servo driver: link lost");
        enter_fault(a, PA10_FAULT_LINK_LOST, -1, 0);
    } else {
        enter_fault(a, PA10_FAULT_IO, -1, 0);
    }
    return PA10_EFAULT;
}

/* ---- supervision ----------------------------------------------------------- */

/*
 * The reply's status words; the first fault found puts the arm in FAULT.
 * They are checked from cause to consequence, so that a fault is reported
 * by the name of what happened rather than by what followed from it: an
 * emergency stop or an axis alarm also switches every servo off, and the
 * comm CPU latches an alarm code for its switches. In order:
 *   1. the comm-CPU switches and "uncontrollable", then the dead-man switch
 *      when monitored (with the comm-CPU alarm code, if any, as the code);
 *   2. an axis alarm code (the first axis that has one);
 *   3. a comm-CPU alarm code;
 *   4. an axis limit bit or "uncontrollable";
 *   5. servo power off where the servo should be on.
 */
static bool supervise(pa10_t *a, const pa10_reply_c_t *r, bool servo_expected, unsigned any)
{
    /* Switch polarity as docs/protocol.md states (one place: these masks). */
    uint16_t c = r->cpu_status;
    unsigned cpu_code = PA10_ALARM_CODE(c);
    static const struct {
        uint16_t mask;
        bool when_set;
        pa10_fault_kind_t kind;
    } cpu_faults[] = {
        {PA10_CPU_ESTOP_OPEN, true, PA10_FAULT_ESTOP},
        {PA10_CPU_UNCONTROLLABLE, true, PA10_FAULT_CPU_UNCONTROLLABLE},
        {PA10_CPU_LIMIT_OPEN, true, PA10_FAULT_LIMIT_SWITCH},
        {PA10_CPU_TEACH_CLOSED, true, PA10_FAULT_TEACH_SWITCH},
    };
    for (size_t k = 0; k < sizeof cpu_faults / sizeof cpu_faults[0]; k++) {
        if (((c & cpu_faults[k].mask) != 0) == cpu_faults[k].when_set) {
            enter_fault(a, cpu_faults[k].kind, -1, cpu_code);
            return false;
        }
    }
    if ((a->opt.trailer_word & PA10_CW_DEADMAN) && !(c & PA10_CPU_DEADMAN_CLOSED)) {
        enter_fault(a, PA10_FAULT_DEADMAN, -1, cpu_code);
        return false;
    }
    /* The usual case in one pass: no used axis reports any bit checked
     * below, nor the comm CPU an alarm code. */
    const uint16_t checked = (uint16_t)(PA10_WITH_ALARM(0u, 0xFFu) | PA10_AX_LIMIT_POS |
                                        PA10_AX_LIMIT_NEG | PA10_AX_UNCONTROLLABLE |
                                        (servo_expected ? PA10_AX_SERVO_OFF : 0u));
    /* any: the status words of the used axes or'ed (store_feedback) */
    if (!cpu_code && !(any & checked))
        return true;
    for (int i = 0; i < PA10_AXES; i++) {
        unsigned code = PA10_ALARM_CODE(r->axis[i].status);
        if (used(a, i) && code) {
            enter_fault(a, PA10_FAULT_AXIS_ALARM, i, code);
            return false;
        }
    }
    if (cpu_code) {
        enter_fault(a, PA10_FAULT_CPU_ALARM, -1, cpu_code);
        return false;
    }
    for (int i = 0; i < PA10_AXES; i++) {
        uint16_t w = r->axis[i].status;
        if (!used(a, i))
            continue;
        if (w & (PA10_AX_LIMIT_POS | PA10_AX_LIMIT_NEG)) {
            enter_fault(a, PA10_FAULT_AXIS_LIMIT, i, w & 3u);
            return false;
        }
        if (w & PA10_AX_UNCONTROLLABLE) {
            enter_fault(a, PA10_FAULT_AXIS_UNCONTROLLABLE, i, 0);
            return false;
        }
    }
    for (int i = 0; servo_expected && i < PA10_AXES; i++) {
        if (used(a, i) && (r->axis[i].status & PA10_AX_SERVO_OFF)) {
            enter_fault(a, PA10_FAULT_AXIS_SERVO_OFF, i, 0);
            return false;
        }
    }
    return true;
}

/* Keep a reply as the feedback; returns the status words of the used axes
 * or'ed together, for supervise's usual case. */
static unsigned store_feedback(pa10_t *a, const pa10_reply_c_t *r)
{
    unsigned any = 0;
#pragma GCC unroll 7
    for (int i = 0; i < PA10_AXES; i++) {
        const double angle = units_counts_to_angle(r->axis[i].angle);
        a->fb.angle[i] = angle;
        a->est_lo[i] = angle; /* measured: no spread */
        a->est_hi[i] = angle;
        a->fb.speed[i] = r->axis[i].speed;
        a->fb.torque[i] = r->axis[i].torque;
        a->fb.status[i] = r->axis[i].status;
        any |= used(a, i) ? r->axis[i].status : 0u;
    }
    a->fb.cpu_status = r->cpu_status;
    a->fb.valid = true;
    return any;
}

/* A C went without its reply: the cabinet executed `prev` over the period
 * (its watchdog is fed by commands): widen the angle bounds by it. */
static void predict(pa10_t *a, const double prev[PA10_AXES])
{
    double speed[PA10_AXES];
    for (int i = 0; i < PA10_AXES; i++)
        speed[i] = a->fb.valid ? pa10_counts_to_speed(a->fb.speed[i]) : prev[i];
    pa10_limit_predict(&a->opt.limits, a->est_lo, a->est_hi, speed, prev);
}

/*
 * One C exchange: every used axis gets `word` and the limit-checked speed
 * of `want` (rad/s, cabinet frame). Returns 0, PA10_ETIMEDOUT (reply
 * missing, command still counted as sent), or an error after entering FAULT.
 */
static int control_exchange(pa10_t *a, uint16_t word, const double want[PA10_AXES],
                            bool servo_expected)
{
    int16_t counts[PA10_AXES];
    const bool moving = (word & PA10_CW_SERVO) && !(word & PA10_CW_BRAKE);
    double prev[PA10_AXES];
#pragma GCC unroll 7
    for (int i = 0; i < PA10_AXES; i++)
        prev[i] = units_counts_to_speed(a->cmd[i]); /* exactly what was sent */
    /* While replies are missing the setpoint is zero: the arm decelerates
     * at each axis's maximum and never accelerates on predicted angles. */
    if (a->link.consecutive_missing > 0)
        want = zero;
    int lrc = pa10_limit_check_guarded(&a->limit_guard, &a->opt.joints, &a->opt.limits, prev,
                                       a->est_lo, a->est_hi, moving ? want : zero, NULL, counts,
                                       &a->clamps);
    if (lrc == PA10_EINVAL || !moving) {
        /* refused, or the servo held by brake or off: the speed command is 0 */
        memset(counts, 0, sizeof counts);
    }

    pa10_cmd_c_t c;
    memset(&c, 0, sizeof c);
    c.seq = a->seq;
    c.trailer = a->opt.trailer_word;
#pragma GCC unroll 7
    for (int i = 0; i < PA10_AXES; i++) {
        if (!used(a, i))
            continue; /* unused slot stays all zero */
        c.axis[i].word = word;
        c.axis[i].speed = counts[i];
    }
    uint8_t out[PA10_LEN_C];
    pa10_encode_c(out, sizeof out, &c);
    memcpy(a->cmd, counts, sizeof counts);
    memcpy(a->fb.command, counts, sizeof counts);
    a->fb.word = word;

    pa10_reply_c_t rep;
    int rc = exchange(a, out, sizeof out, &rep);
    if (rc == PA10_OK) {
        const unsigned any = store_feedback(a, &rep);
        if (!supervise(a, &rep, servo_expected, any))
            return PA10_EFAULT;
        return PA10_OK;
    }
    if (rc == PA10_ETIMEDOUT) {
        predict(a, prev);
        return rc;
    }
    return link_failed(a, rc);
}

/* ---- motion sources ------------------------------------------------------ */

/* Every speed count of a command is 0. */
static bool all_zero(const int16_t *c)
{
    for (int i = 0; i < PA10_AXES; i++)
        if (c[i] != 0)
            return false;
    return true;
}

static void capture_hold(pa10_t *a)
{
    memcpy(a->hold, a->fb.angle, sizeof a->hold);
    a->holding = true;
}

static bool near_hold(const pa10_t *a, double tol)
{
    for (int i = 0; i < PA10_AXES; i++)
        if (fabs(a->hold[i] - a->fb.angle[i]) > tol)
            return false;
    return true;
}

/* Position hold: a P loop toward the hold target at a limited speed. */
static void hold_speed(const pa10_t *a, double want[PA10_AXES])
{
    for (int i = 0; i < PA10_AXES; i++) {
        double vmax = a->opt.hold_speed * a->opt.joints.joint[i].max_speed;
        double v = a->opt.hold_gain * (a->hold[i] - a->fb.angle[i]);
        want[i] = v > vmax ? vmax : v < -vmax ? -vmax : v;
    }
}

/* Decelerate to zero, then capture the hold target once the arm has stopped. */
static void decel_or_hold(pa10_t *a, double want[PA10_AXES])
{
    if (a->holding) {
        hold_speed(a, want);
        return;
    }
    memset(want, 0, sizeof(double) * PA10_AXES);
    if (!all_zero(a->cmd)) { /* still decelerating */
        a->req.hold_timer = 0.0;
        return;
    }
    bool still = true;
    for (int i = 0; i < PA10_AXES; i++)
        if (fabs(pa10_counts_to_speed(a->fb.speed[i])) > 0.0005)
            still = false;
    a->req.hold_timer += 1.0 / a->opt.rate;
    if (still || a->req.hold_timer >= 0.05)
        capture_hold(a);
}

static bool setpoint_fresh(pa10_t *a)
{
    if (!a->sp_valid)
        return false;
    /* older than the timeout at this cycle's start (pace); a setpoint given
     * in the wake callback is younger than that start, never stale */
    if (a->fb.time_ns > a->sp_time + a->sp_timeout_ns) {
        a->sp_valid = false; /* stale: never applied again */
        return false;
    }
    return true;
}

static int run_motion(pa10_t *a)
{
    double want[PA10_AXES];
    if (a->state == PA10_STATE_ACTIVE && a->flag == 0 && setpoint_fresh(a)) {
        a->holding = false;
        memcpy(want, a->setpoint, sizeof want);
    } else {
        decel_or_hold(a, want);
    }
    return control_exchange(a, PA10_WORD_VELOCITY, want, true);
}

/* ---- trajectories ---------------------------------------------------------- */

/* How far axis i moves in the trajectory from req.q0 to req.target (0 if unused). */
static double traj_delta(const pa10_t *a, int i)
{
    return used(a, i) ? a->req.target[i] - a->req.q0[i] : 0.0;
}

/* Plan a synchronised trapezoid from the measured angles to req.target. */
static void traj_plan(pa10_t *a)
{
    pa10_request_t *r = &a->req;
    double sdot = INFINITY, sddot = INFINITY;
    for (int i = 0; i < PA10_AXES; i++) {
        r->q0[i] = a->fb.angle[i];
        double d = fabs(traj_delta(a, i));
        if (d < 1e-9)
            continue;
        const pa10_joint_t *j = &a->opt.joints.joint[i];
        double v = a->opt.init_speed * j->max_speed / d;
        /* plan with headroom below the table's acceleration, so that the
         * position correction never saturates the acceleration limit */
        double acc = TRAJ_ACCEL_FRACTION * j->max_accel / d;
        if (v < sdot)
            sdot = v;
        if (acc < sddot)
            sddot = acc;
    }
    if (!isfinite(sdot)) {
        r->duration = 0.0;
        r->sdot = r->sddot = 0.0;
        return;
    }
    if (sdot * sdot / sddot > 1.0)
        sdot = sqrt(sddot); /* triangle: the peak is reached at s = 1/2 */
    r->sdot = sdot;
    r->sddot = sddot;
    r->duration = 1.0 / sdot + sdot / sddot;
}

/* Normalised progress s(t) and its rate. */
static void traj_eval(const pa10_request_t *r, double t, double *s, double *sv)
{
    double ta = r->sdot / r->sddot, T = r->duration;
    if (t <= 0.0) {
        *s = 0.0;
        *sv = 0.0;
    } else if (t < ta) {
        *s = 0.5 * r->sddot * t * t;
        *sv = r->sddot * t;
    } else if (t < T - ta) {
        *s = 0.5 * r->sddot * ta * ta + r->sdot * (t - ta);
        *sv = r->sdot;
    } else if (t < T) {
        double u = T - t;
        *s = 1.0 - 0.5 * r->sddot * u * u;
        *sv = r->sddot * u;
    } else {
        *s = 1.0;
        *sv = 0.0;
    }
}

/* One cycle of trajectory following; returns true when the target is reached. */
static bool traj_step(pa10_t *a, double want[PA10_AXES])
{
    pa10_request_t *r = &a->req;
    double t = secs(now(a) - r->t0) + 1.0 / a->opt.rate;
    if (t >= r->duration) {
        memcpy(a->hold, r->target, sizeof a->hold);
        a->holding = true;
        hold_speed(a, want);
        return true;
    }
    double s, sv;
    traj_eval(r, t, &s, &sv);
    for (int i = 0; i < PA10_AXES; i++) {
        double dq = traj_delta(a, i);
        double ref = r->q0[i] + dq * s;
        double vmax = a->opt.init_speed * a->opt.joints.joint[i].max_speed;
        double v = dq * sv + a->opt.hold_gain * (ref - a->fb.angle[i]);
        want[i] = v > vmax ? vmax : v < -vmax ? -vmax : v;
    }
    return false;
}

/* ---- requests: planning ------------------------------------------------ */

/* A script under construction. */
typedef struct script {
    uint8_t ph[PA10_SCRIPT_MAX];
    unsigned n;
} script_t;

static void script_add(script_t *s, enum phase p)
{
    if (s->n < PA10_SCRIPT_MAX)
        s->ph[s->n++] = (uint8_t)p;
}

static bool in_control_state(pa10_state_t s)
{
    return s == PA10_STATE_HOLD || s == PA10_STATE_ACTIVE || s == PA10_STATE_MONITOR;
}

/* reset (and the first part of init): stop safely, clear, S, servo on, hold. */
static int plan_reset(pa10_t *a, script_t *s)
{
    if (a->control_mode && a->state != PA10_STATE_MONITOR) {
        script_add(s, PH_DECEL);
        script_add(s, PH_BRAKE_DWELL);
        script_add(s, PH_END_CMD);
    } else if (a->control_mode || a->state == PA10_STATE_FAULT ||
               a->state == PA10_STATE_BRAKE_RELEASE) {
        script_add(s, PH_END_CMD); /* make sure the cabinet is in stop mode */
    }
    if (a->state == PA10_STATE_ENDED)
        script_add(s, PH_REOPEN);
    script_add(s, PH_ALARM_CLEAR);
    script_add(s, PH_START);
    script_add(s, PH_SERVO_ON);
    script_add(s, PH_MOVE_HERE);
    return PA10_OK;
}

static int plan_init(pa10_t *a, script_t *s, double target[PA10_AXES])
{
    plan_reset(a, s);
    script_add(s, PH_TRAJ);
    script_add(s, PH_SETTLE);
    for (int i = 0; i < PA10_AXES; i++)
        target[i] = a->opt.sign[i] * a->opt.standby[i] + a->opt.offset[i];
    return PA10_OK;
}

static int plan_move_to(pa10_t *a, script_t *s, const double *arg, double target[PA10_AXES])
{
    if (a->state != PA10_STATE_HOLD)
        return PA10_ESTATE;
    for (int i = 0; i < PA10_AXES; i++) {
        if (!isfinite(arg[i]))
            return PA10_ENONFINITE;
        target[i] = a->opt.sign[i] * arg[i] + a->opt.offset[i];
        if (!used(a, i))
            target[i] = a->fb.angle[i];
        if (fabs(target[i]) > a->opt.joints.joint[i].soft_limit)
            return PA10_ERANGE;
    }
    script_add(s, PH_TRAJ);
    script_add(s, PH_SETTLE);
    return PA10_OK;
}

static int plan_off(const pa10_t *a, script_t *s)
{
    if (a->state != PA10_STATE_HOLD && a->state != PA10_STATE_ACTIVE)
        return PA10_ESTATE;
    script_add(s, PH_WAIT_HOLD);
    return PA10_OK;
}

static int plan_end(const pa10_t *a, script_t *s)
{
    pa10_state_t st = a->state;
    if (a->control_mode && st != PA10_STATE_MONITOR) {
        script_add(s, PH_DECEL);
        script_add(s, PH_BRAKE_DWELL);
    }
    if (a->control_mode)
        script_add(s, PH_SERVO_OFF);
    if (a->control_mode || st == PA10_STATE_BRAKE_RELEASE || st == PA10_STATE_FAULT)
        script_add(s, PH_END_CMD);
    script_add(s, PH_CLOSE);
    return PA10_OK;
}

static int plan_monitor(const pa10_t *a, script_t *s)
{
    pa10_state_t st = a->state;
    if (st != PA10_STATE_OPEN && st != PA10_STATE_HOLD && st != PA10_STATE_ENDED &&
        st != PA10_STATE_FAULT)
        return PA10_ESTATE;
    if (st == PA10_STATE_HOLD) {
        script_add(s, PH_DECEL);
        script_add(s, PH_BRAKE_DWELL);
    } else {
        if (st == PA10_STATE_ENDED)
            script_add(s, PH_REOPEN);
        script_add(s, PH_START);
    }
    script_add(s, PH_MONITOR);
    return PA10_OK;
}

static int plan_brake_release(const pa10_t *a, script_t *s)
{
    if (a->state == PA10_STATE_ENDED)
        script_add(s, PH_REOPEN);
    script_add(s, PH_BRAKE_FREE);
    return PA10_OK;
}

/* The script of `op` in the current state, or why it cannot start. */
static int plan(pa10_t *a, pa10_op_t op, const double *arg, script_t *s,
                double target[PA10_AXES])
{
    switch (op) {
    case PA10_OP_RESET:
        return plan_reset(a, s);
    case PA10_OP_INIT:
        return plan_init(a, s, target);
    case PA10_OP_MOVE_TO:
        return plan_move_to(a, s, arg, target);
    case PA10_OP_OFF:
        return plan_off(a, s);
    case PA10_OP_END:
        return plan_end(a, s);
    case PA10_OP_MONITOR:
        return plan_monitor(a, s);
    case PA10_OP_BRAKE_RELEASE:
        return plan_brake_release(a, s);
    default:
        return PA10_EINVAL;
    }
}

/* Whether `op` may start now: reset, init and end may replace a running
 * request; nothing replaces end. */
static int may_start(const pa10_t *a, pa10_op_t op, const double *arg)
{
    if (!valid(a) || (op == PA10_OP_MOVE_TO && !arg))
        return PA10_EINVAL;
    if (a->state == PA10_STATE_CLOSED)
        return PA10_ESTATE;
    if (a->req.op == PA10_OP_END ||
        (a->req.op != PA10_OP_NONE && op != PA10_OP_END && op != PA10_OP_RESET &&
         op != PA10_OP_INIT))
        return PA10_EBUSY;
    return PA10_OK;
}

/*
 * Start a request: plan its script and install it. Every service request,
 * brake release included, starts here; the checks of `may_start` come
 * first for the public calls (pa10_brake_release makes its own).
 */
static int start_request(pa10_t *a, pa10_op_t op, const double *arg)
{
    script_t s = {{0}, 0};
    double target[PA10_AXES] = {0};
    if (op == PA10_OP_END && a->state == PA10_STATE_ENDED) {
        a->req.op = PA10_OP_NONE; /* already ended: nothing to do */
        a->req.result = PA10_OK;
        return PA10_OK;
    }
    int rc = plan(a, op, arg, &s, target);
    if (rc)
        return rc;
    if (!in_control_state(a->state))
        a->next_deadline = 0; /* restart the cycle grid after an idle state */
    if (a->state == PA10_STATE_FAULT)
        a->link.consecutive_missing = 0; /* recovery starts with a clean count */
    memset(&a->req, 0, sizeof a->req);
    a->req.op = op;
    a->req.result = 1;
    if (op == PA10_OP_INIT || op == PA10_OP_MOVE_TO)
        memcpy(a->req.target, target, sizeof target);
    memcpy(a->req.script, s.ph, sizeof a->req.script);
    a->req.script_len = (uint8_t)s.n;
    return PA10_OK;
}

static int start_public_request(pa10_t *a, pa10_op_t op, const double *arg)
{
    int rc = may_start(a, op, arg);
    if (rc)
        return rc;
    if (op == PA10_OP_BRAKE_RELEASE)
        return PA10_EINVAL; /* only through pa10_brake_release */
    return start_request(a, op, arg);
}

/* ---- requests: the phases ------------------------------------------------ */

/* What a phase did this cycle. */
enum flow {
    FLOW_WAIT, /* exchanged a frame; the phase goes on next cycle */
    FLOW_DONE, /* exchanged a frame; the phase is over */
    FLOW_NEXT, /* exchanged nothing and is over: the next phase runs now */
    FLOW_STOP  /* the request ends now with the phase's return value */
};

typedef int (*phase_fn)(pa10_t *a, enum flow *f);

static void finish(pa10_t *a, int result)
{
    a->req.result = result;
    a->req.op = PA10_OP_NONE;
}

static void next_phase(pa10_t *a)
{
    a->req.phase++;
    a->req.step = 0;
    a->req.phase_started = false;
    a->req.hold_timer = 0.0;
}

static enum flow done_if(bool done)
{
    return done ? FLOW_DONE : FLOW_WAIT;
}

/* Take the running phase's start time on its first cycle. */
static void phase_start(pa10_t *a)
{
    if (!a->req.phase_started) {
        a->req.phase_started = true;
        a->req.t0 = now(a);
    }
}

/* A dwell of `d` seconds sending `word` with zero speed. */
static int dwell(pa10_t *a, uint16_t word, double d, bool servo_expected, enum flow *f)
{
    phase_start(a);
    int rc = control_exchange(a, word, zero, servo_expected);
    *f = done_if(secs(now(a) - a->req.t0) + 0.5 / a->opt.rate >= d);
    return rc;
}

/* One S, E or T, retried each cycle until its reply comes. */
static int short_phase(pa10_t *a, char cmd, enum flow *f)
{
    int rc = send_short(a, cmd);
    *f = FLOW_WAIT;
    if (rc == PA10_OK) {
        *f = FLOW_DONE;
        return PA10_OK;
    }
    if (rc == PA10_ETIMEDOUT)
        return PA10_OK; /* retried next cycle */
    return link_failed(a, rc);
}

static int ph_decel(pa10_t *a, enum flow *f)
{
    a->holding = false;
    int rc = control_exchange(a, PA10_WORD_VELOCITY, zero, true);
    *f = done_if(all_zero(a->cmd));
    return rc;
}

static int ph_brake_dwell(pa10_t *a, enum flow *f)
{
    return dwell(a, PA10_WORD_HOLD, a->opt.brake_dwell, true, f);
}

static int ph_servo_off(pa10_t *a, enum flow *f)
{
    return dwell(a, a->opt.servo_off_word, a->opt.servo_off_dwell, false, f);
}

static int ph_end_cmd(pa10_t *a, enum flow *f)
{
    int rc = short_phase(a, PA10_CMD_END, f);
    if (*f == FLOW_DONE)
        a->control_mode = false;
    return rc;
}

static int ph_reopen(pa10_t *a, enum flow *f)
{
    int rc = a->ops->reopen ? a->ops->reopen(a->tstate) : PA10_ENOTSUP;
    if (rc) {
        *f = FLOW_STOP;
        return rc;
    }
    set_state(a, PA10_STATE_OPEN);
    a->link.consecutive_missing = 0;
    *f = FLOW_NEXT;
    return PA10_OK;
}

static int ph_alarm_clear(pa10_t *a, enum flow *f)
{
    pa10_request_t *r = &a->req;
    while (r->step < PA10_AXES && !used(a, (int)r->step))
        r->step++;
    if (r->step >= PA10_AXES) {
        *f = FLOW_NEXT;
        return PA10_OK;
    }
    uint8_t out[PA10_LEN_A];
    pa10_encode_a(out, sizeof out, a->seq, (uint16_t)(r->step + a->opt.axis_base));
    int e = exchange(a, out, sizeof out, NULL);
    *f = FLOW_WAIT; /* the next cycle clears the next axis, or moves on */
    if (e == PA10_OK)
        r->step++;
    else if (e != PA10_ETIMEDOUT)
        return link_failed(a, e);
    return PA10_OK;
}

static int ph_start(pa10_t *a, enum flow *f)
{
    int rc = short_phase(a, PA10_CMD_START, f);
    if (*f == FLOW_DONE) {
        a->control_mode = true;
        memset(a->cmd, 0, sizeof a->cmd);
    }
    return rc;
}

static int ph_servo_on(pa10_t *a, enum flow *f)
{
    return dwell(a, PA10_WORD_HOLD, a->opt.servo_on_dwell, false, f);
}

static int ph_move_here(pa10_t *a, enum flow *f)
{
    capture_hold(a);
    set_state(a, PA10_STATE_HOLD);
    *f = FLOW_NEXT;
    return PA10_OK;
}

static int ph_traj(pa10_t *a, enum flow *f)
{
    double want[PA10_AXES];
    if (!a->req.phase_started) {
        phase_start(a);
        traj_plan(a);
    }
    bool done = traj_step(a, want);
    int rc = control_exchange(a, PA10_WORD_VELOCITY, want, true);
    *f = done_if(done);
    return rc;
}

static int ph_settle(pa10_t *a, enum flow *f)
{
    double want[PA10_AXES];
    phase_start(a);
    hold_speed(a, want);
    int rc = control_exchange(a, PA10_WORD_VELOCITY, want, true);
    *f = done_if(near_hold(a, SETTLE_TOL) || secs(now(a) - a->req.t0) >= SETTLE_MAX);
    return rc;
}

static int ph_wait_hold(pa10_t *a, enum flow *f)
{
    double want[PA10_AXES];
    set_state(a, PA10_STATE_HOLD);
    decel_or_hold(a, want);
    int rc = control_exchange(a, PA10_WORD_VELOCITY, want, true);
    *f = done_if(a->holding);
    return rc;
}

static int ph_close(pa10_t *a, enum flow *f)
{
    a->ops->close(a->tstate);
    a->control_mode = false;
    set_state(a, PA10_STATE_ENDED);
    *f = FLOW_NEXT;
    return PA10_OK;
}

static int ph_monitor(pa10_t *a, enum flow *f)
{
    set_state(a, PA10_STATE_MONITOR);
    *f = FLOW_NEXT;
    return PA10_OK;
}

static int ph_brake_free(pa10_t *a, enum flow *f)
{
    int rc = short_phase(a, PA10_CMD_BRAKE_FREE, f);
    if (*f == FLOW_DONE)
        set_state(a, PA10_STATE_BRAKE_RELEASE);
    return rc;
}

/* The phase table: what each phase does, and whether it exchanges nothing
 * (such a phase that follows a finished one runs in the same cycle). */
static const struct phase_desc {
    phase_fn run;
    bool quick;
} phases[PH_COUNT] = {
    [PH_DECEL] = {ph_decel, false},
    [PH_BRAKE_DWELL] = {ph_brake_dwell, false},
    [PH_SERVO_OFF] = {ph_servo_off, false},
    [PH_END_CMD] = {ph_end_cmd, false},
    [PH_REOPEN] = {ph_reopen, false},
    [PH_ALARM_CLEAR] = {ph_alarm_clear, false},
    [PH_START] = {ph_start, false},
    [PH_SERVO_ON] = {ph_servo_on, false},
    [PH_MOVE_HERE] = {ph_move_here, true},
    [PH_TRAJ] = {ph_traj, false},
    [PH_SETTLE] = {ph_settle, false},
    [PH_WAIT_HOLD] = {ph_wait_hold, false},
    [PH_CLOSE] = {ph_close, true},
    [PH_MONITOR] = {ph_monitor, true},
    [PH_BRAKE_FREE] = {ph_brake_free, false},
};

/* ---- requests: the runner ------------------------------------------------- */

static enum phase current_phase(const pa10_t *a)
{
    return (enum phase)a->req.script[a->req.phase];
}

static bool script_over(const pa10_t *a)
{
    return a->req.phase >= a->req.script_len;
}

/*
 * A phase that exchanged a frame is over. Phases without traffic that
 * follow run in this same cycle, so that a request ends in the cycle of its
 * last exchange: the next cycle then sends the C the cabinet expects every
 * cycle (no cycle without a frame in control mode).
 */
static void phase_over(pa10_t *a)
{
    enum flow f;
    next_phase(a);
    while (!script_over(a) && phases[current_phase(a)].quick) {
        (void)phases[current_phase(a)].run(a, &f);
        next_phase(a);
    }
    if (script_over(a))
        finish(a, a->req.result < 0 ? a->req.result : PA10_OK);
}

/* The arm went to FAULT during a request (enter_fault ended any but end). */
static int fault_in_request(pa10_t *a)
{
    if (a->req.op != PA10_OP_END)
        return PA10_EFAULT;
    /* end goes on to close the link (entering FAULT already sent E where
     * the link was alive) */
    while (!script_over(a) && current_phase(a) != PH_CLOSE)
        a->req.phase++;
    if (a->fault.kind == PA10_FAULT_LINK_LOST || a->fault.kind == PA10_FAULT_IO)
        a->req.result = PA10_ELINK;
    return PA10_EFAULT;
}

/*
 * Run the current request for one cycle: execute phases until one of them
 * exchanged a frame this cycle (at most one exchange per cycle, except
 * entering FAULT).
 */
static int request_step(pa10_t *a)
{
    for (;;) {
        if (script_over(a)) {
            finish(a, a->req.result < 0 ? a->req.result : PA10_OK); /* e.g. end's ELINK */
            return PA10_OK;
        }
        enum flow f = FLOW_WAIT;
        int rc = phases[current_phase(a)].run(a, &f);
        if (f == FLOW_STOP) {
            finish(a, rc);
            return rc;
        }
        if (f == FLOW_NEXT) {
            next_phase(a);
            continue;
        }
        if (rc == PA10_EFAULT)
            return fault_in_request(a);
        if (f == FLOW_DONE)
            phase_over(a);
        return rc;
    }
}

/* ---- the cycle ------------------------------------------------------------- */

static void pace(pa10_t *a)
{
    uint64_t t = now(a);
    if (a->opt.pacing) {
        if (a->next_deadline == 0)
            a->next_deadline = t;
        if (t <= a->next_deadline) {
            a->clock.sleep_until(a->clock.ctx, a->next_deadline);
            t = now(a);
            a->next_deadline += a->period_ns;
        } else {
            /* overrun: go at once, then realign to the grid (no catch-up burst) */
            a->link.overruns++;
            uint64_t late = t - a->next_deadline;
            a->next_deadline += (late / a->period_ns + 1) * a->period_ns;
        }
    }
    if (a->last_start) {
        uint64_t d = t - a->last_start;
        a->link.last_cycle_ns = d;
        if (d > a->link.worst_cycle_ns)
            a->link.worst_cycle_ns = d;
    }
    a->last_start = t;
    a->fb.time_ns = t;
    a->fb.cycle++;
}

int pa10_cycle(pa10_t *a)
{
    if (!valid(a))
        return PA10_EINVAL;
    if (a->state == PA10_STATE_CLOSED)
        return PA10_ESTATE;
    pace(a);
    if (a->wake_fn)
        a->wake_fn(a, a->wake_ctx); /* the last moment for this cycle's setpoint */
    pa10_state_t before = a->state;
    int rc;
    if (a->req.op != PA10_OP_NONE) {
        rc = request_step(a);
    } else {
        switch (a->state) {
        case PA10_STATE_HOLD:
        case PA10_STATE_ACTIVE:
            rc = run_motion(a);
            break;
        case PA10_STATE_MONITOR:
            rc = control_exchange(a, a->opt.servo_off_word, zero, false);
            break;
        default:
            rc = PA10_OK;
            break;
        }
    }
    if (rc == PA10_ETIMEDOUT)
        rc = PA10_OK; /* one missing reply is counted, not an error */
    if (rc == PA10_EFAULT && before == PA10_STATE_FAULT)
        rc = PA10_OK;
    return rc;
}

/* ---- blocking calls ------------------------------------------------------ */

/*
 * A cancelled request stops safely. During a motion of an arm that is
 * already holding (init's trajectory, move_to, off) it decelerates and
 * holds there: HOLD. Anywhere else in a sequence (between S and the
 * captured hold target, in a dwell, before E) the servo state and the
 * feedback may not be fresh, so the cabinet is sent E (brakes on, stop
 * mode) and the arm is OPEN: reset again.
 */
static void cancel(pa10_t *a)
{
    enum phase p = current_phase(a);
    a->req.op = PA10_OP_NONE;
    a->req.result = PA10_ECANCELED;
    a->sp_valid = false;
    a->holding = false;
    if ((p == PH_TRAJ || p == PH_SETTLE || p == PH_WAIT_HOLD) &&
        (a->state == PA10_STATE_HOLD || a->state == PA10_STATE_ACTIVE)) {
        set_state(a, PA10_STATE_HOLD);
        return;
    }
    if (a->control_mode) {
        (void)send_short(a, PA10_CMD_END);
        a->control_mode = false;
    }
    if (in_control_state(a->state))
        set_state(a, PA10_STATE_OPEN);
}

static int run_request(pa10_t *a)
{
    for (;;) {
        int st = pa10_request_status(a);
        if (st != 1)
            return st;
        int rc = pa10_cycle(a);
        if (rc == PA10_EINVAL || rc == PA10_ESTATE)
            return rc;
        /* called after every cycle, the last one included; only a request
         * still in progress can be cancelled */
        bool stop = a->cycle_fn && a->cycle_fn(a, a->cycle_ctx);
        if (stop && a->req.op != PA10_OP_NONE) {
            cancel(a);
            return PA10_ECANCELED;
        }
    }
}

static int blocking(pa10_t *a, pa10_op_t op, const double *arg)
{
    int rc = start_public_request(a, op, arg);
    if (rc)
        return rc;
    return run_request(a);
}

int pa10_request(pa10_t *a, pa10_op_t op, const double *arg)
{
    return start_public_request(a, op, arg);
}

int pa10_request_status(const pa10_t *a)
{
    if (!valid(a))
        return PA10_EINVAL;
    return a->req.op != PA10_OP_NONE ? 1 : a->req.result;
}

pa10_op_t pa10_request_op(const pa10_t *a)
{
    return valid(a) ? a->req.op : PA10_OP_NONE;
}

int pa10_reset(pa10_t *a)
{
    return blocking(a, PA10_OP_RESET, NULL);
}

int pa10_init(pa10_t *a)
{
    return blocking(a, PA10_OP_INIT, NULL);
}

int pa10_off(pa10_t *a)
{
    return blocking(a, PA10_OP_OFF, NULL);
}

int pa10_end(pa10_t *a)
{
    return blocking(a, PA10_OP_END, NULL);
}

int pa10_move_to(pa10_t *a, const double th[PA10_AXES])
{
    return blocking(a, PA10_OP_MOVE_TO, th);
}

int pa10_monitor(pa10_t *a)
{
    return blocking(a, PA10_OP_MONITOR, NULL);
}

int pa10_brake_release(pa10_t *a, uint32_t confirm)
{
    if (!valid(a))
        return PA10_EINVAL;
    if (a->state != PA10_STATE_OPEN && a->state != PA10_STATE_ENDED)
        return PA10_ESTATE;
    if (a->req.op != PA10_OP_NONE)
        return PA10_EBUSY;
    if (confirm != PA10_BRAKE_RELEASE_CONFIRM) {
        set_detail(a, "brake release needs PA10_BRAKE_RELEASE_CONFIRM: the arm can fall");
        return PA10_ECONFIRM;
    }
    int rc = start_request(a, PA10_OP_BRAKE_RELEASE, NULL);
    if (rc)
        return rc;
    return run_request(a);
}

/* ---- immediate calls ---------------------------------------------------- */

static int motion_state(const pa10_t *a)
{
    if (!valid(a))
        return PA10_EINVAL;
    if (a->state != PA10_STATE_HOLD && a->state != PA10_STATE_ACTIVE)
        return PA10_ESTATE;
    if (a->req.op != PA10_OP_NONE)
        return PA10_EBUSY;
    return PA10_OK;
}

int pa10_move_here(pa10_t *a)
{
    int rc = motion_state(a);
    if (rc)
        return rc;
    capture_hold(a);
    a->sp_valid = false;
    return PA10_OK;
}

int pa10_on(pa10_t *a)
{
    int rc = motion_state(a);
    if (rc)
        return rc;
    set_state(a, PA10_STATE_ACTIVE); /* setpoints written before on are dropped */
    return PA10_OK;
}

int pa10_set_flg(pa10_t *a, int flg)
{
    if (!valid(a))
        return PA10_EINVAL;
    if (flg != 0 && flg != 1 && flg != 2)
        return PA10_EINVAL;
    a->flag = flg == 1;
    a->sp_valid = false; /* never apply a setpoint written before the change */
    return PA10_OK;
}

int pa10_get_flg(const pa10_t *a)
{
    return valid(a) ? a->flag : 0;
}

int pa10_set_velocity(pa10_t *a, const double vel[PA10_AXES])
{
    if (!valid(a) || !vel)
        return PA10_EINVAL;
    bool bad = false;
    for (int i = 0; i < PA10_AXES; i++) {
        if (!isfinite(vel[i])) {
            a->clamps.n[i][PA10_CLAMP_NONFINITE]++;
            bad = true;
        }
    }
    if (bad) {
        a->sp_valid = false; /* vector dropped; the arm decelerates and holds */
        return PA10_ENONFINITE;
    }
    if (a->state != PA10_STATE_ACTIVE || a->flag || a->req.op != PA10_OP_NONE)
        return PA10_OK; /* accepted and dropped, never applied later */
    for (int i = 0; i < PA10_AXES; i++)
        a->setpoint[i] = a->opt.sign[i] * vel[i];
    a->sp_valid = true;
    a->sp_time = now(a);
    return PA10_OK;
}

/* ---- readback ---------------------------------------------------------- */

int pa10_get_angles(const pa10_t *a, double th[PA10_AXES])
{
    if (!valid(a) || !th)
        return PA10_EINVAL;
    for (int i = 0; i < PA10_AXES; i++)
        th[i] = a->opt.sign[i] * (a->fb.angle[i] - a->opt.offset[i]);
    return PA10_OK;
}

int pa10_get_feedback(const pa10_t *a, pa10_feedback_t *fb)
{
    if (!valid(a) || !fb)
        return PA10_EINVAL;
    const pa10_feedback_store_t *in = &a->fb;
    memset(fb, 0, sizeof *fb);
    fb->time_ns = in->time_ns;
    fb->cycle = in->cycle;
    fb->valid = in->valid;
    fb->cpu_status = in->cpu_status;
    fb->word = in->word;
    for (int i = 0; i < PA10_AXES; i++) {
        double s = a->opt.sign[i];
        double rated = a->opt.joints.joint[i].rated_torque;
        fb->angle[i] = s * (in->angle[i] - a->opt.offset[i]);
        fb->speed[i] = s * pa10_counts_to_speed(in->speed[i]);
        fb->torque[i] = s * pa10_counts_to_torque(in->torque[i], rated);
        fb->command[i] = s * pa10_counts_to_speed(in->command[i]);
        fb->status[i] = in->status[i];
    }
    return PA10_OK;
}

pa10_state_t pa10_get_state(const pa10_t *a)
{
    return valid(a) ? a->state : PA10_STATE_CLOSED;
}

const char *pa10_state_name(pa10_state_t s)
{
    static const char *const names[] = {"closed", "open",  "hold",  "active",
                                        "monitor", "brake-release", "fault", "ended"};
    return (unsigned)s < sizeof names / sizeof names[0] ? names[s] : "?";
}

int pa10_get_fault(const pa10_t *a, pa10_fault_info_t *info)
{
    if (!valid(a) || !info)
        return PA10_EINVAL;
    *info = a->fault;
    return PA10_OK;
}

const char *pa10_fault_name(pa10_fault_kind_t k)
{
    static const char *const names[] = {
        "none",          "axis alarm",       "axis limit",        "axis uncontrollable",
        "axis servo off", "comm-CPU alarm",  "emergency stop",    "comm-CPU uncontrollable",
        "limit switch",  "teaching switch",  "dead-man released", "link lost",
        "transport I/O error"};
    return (unsigned)k < sizeof names / sizeof names[0] ? names[k] : "?";
}

int pa10_get_link_stats(const pa10_t *a, pa10_link_stats_t *st)
{
    if (!valid(a) || !st)
        return PA10_EINVAL;
    *st = a->link;
    st->success_rate = a->window_len ? (double)a->window_good / (double)a->window_len : 0.0;
    return PA10_OK;
}

int pa10_get_limit_counters(const pa10_t *a, pa10_limit_counters_t *c)
{
    if (!valid(a) || !c)
        return PA10_EINVAL;
    *c = a->clamps;
    return PA10_OK;
}

int pa10_get_options(const pa10_t *a, pa10_options_t *o)
{
    if (!valid(a) || !o)
        return PA10_EINVAL;
    *o = a->opt;
    return PA10_OK;
}

int pa10_last_os_error(const pa10_t *a)
{
    return valid(a) ? a->os_error : 0;
}

const char *pa10_error_detail(const pa10_t *a)
{
    return a ? a->detail : "";
}

const pa10_transport_ops_t *pa10_get_transport(const pa10_t *a, void **state)
{
    if (!valid(a))
        return NULL;
    if (state)
        *state = a->tstate;
    return a->ops;
}

int pa10_set_cycle_callback(pa10_t *a, pa10_cycle_fn fn, void *ctx)
{
    if (!valid(a))
        return PA10_EINVAL;
    a->cycle_fn = fn;
    a->cycle_ctx = ctx;
    return PA10_OK;
}

int pa10_set_wake_callback(pa10_t *a, pa10_wake_fn fn, void *ctx)
{
    if (!valid(a))
        return PA10_EINVAL;
    a->wake_fn = fn;
    a->wake_ctx = ctx;
    return PA10_OK;
}

int pa10_set_trace(pa10_t *a, pa10_trace_fn fn, void *ctx)
{
    if (!valid(a))
        return PA10_EINVAL;
    a->trace_fn = fn;
    a->trace_ctx = ctx;
    return PA10_OK;
}

/* ---- attach / close ------------------------------------------------------ */

void *pa10_transport_storage(pa10_t *a, size_t *size)
{
    if (!a)
        return NULL;
    if (size)
        *size = sizeof a->transport;
    return a->transport;
}

/* ---- the caller's build ----------------------------------------------------- */

/* The magic stays the first field in every layout: a refused handle gets
 * only it cleared (see pa10_open_checked in <pa10/pa10.h>). */
_Static_assert(offsetof(pa10_t, magic) == 0, "the magic is the handle's first field");

int pa10_abi_check(unsigned version, size_t handle_size)
{
    if ((version >> 16) != PA10_VERSION_MAJOR || handle_size != sizeof(pa10_t))
        return PA10_EABI;
    return PA10_OK;
}

size_t pa10_handle_size(void)
{
    return sizeof(pa10_t);
}

size_t pa10_handle_align(void)
{
    return _Alignof(pa10_t);
}

/* PA10_EABI for a caller built otherwise, writing nothing of its handle but
 * the magic (when its handle has room for it). */
static int abi_refuse(pa10_t *a, unsigned version, size_t handle_size)
{
    if (pa10_abi_check(version, handle_size) == PA10_OK)
        return PA10_OK;
    if (a && handle_size >= sizeof a->magic)
        a->magic = 0;
    return PA10_EABI;
}

int pa10_attach_checked(pa10_t *a, const pa10_transport_ops_t *ops, void *state,
                        const pa10_clock_t *clock, const pa10_options_t *opts, unsigned version,
                        size_t handle_size)
{
    int abi = abi_refuse(a, version, handle_size);
    if (abi)
        return abi;
    if (!a || !ops || !ops->send || !ops->recv || !ops->close)
        return PA10_EINVAL;
    pa10_options_t o;
    if (opts)
        o = *opts;
    else
        pa10_options_default(&o);
    int rc = check_options(&o);
    if (rc) {
        set_detail(a, "invalid option value");
        return rc;
    }
    pa10_clock_t clk;
    if (clock)
        clk = *clock;
    else if (!ops->clock || ops->clock(state, &clk) != PA10_OK)
        return PA10_EINVAL;
    if (!clk.now || !clk.sleep_until)
        return PA10_EINVAL;

    pa10_link_props_t props;
    memset(&props, 0, sizeof props);
    if (ops->props)
        ops->props(state, &props);
    if (!o.force_rate) {
        if (o.rate < PA10_RATE_MIN) {
            set_detail(a, "cycle rate below the minimum of 500 Hz (force it to override)");
            return PA10_ERATE;
        }
        if (props.max_rate > 0.0 && o.rate > props.max_rate) {
            set_detail(a, "cycle rate beyond this link's bit budget (force it to override)");
            return PA10_ERATE;
        }
    }

    memset(a, 0, offsetof(pa10_t, transport)); /* all but the transport's own state */

    a->magic = ARM_MAGIC;
    a->opt = o;
    a->opt.limits.period = 1.0 / o.rate;
    /* validated once here (check_options did); each cycle only compares the stamp */
    (void)pa10_limit_prepare(&a->limit_guard, &a->opt.joints, &a->opt.limits);
    if (props.virtual_time)
        a->opt.pacing = true; /* simulated time only advances by pacing; it costs nothing */
    a->ops = ops;
    a->tstate = state;
    a->clock = clk;
    a->period_ns = to_ns(1.0 / o.rate);
    if (a->period_ns == 0)
        a->period_ns = 1;
    a->reply_ns = (uint64_t)((double)a->period_ns * a->opt.reply_deadline);
    a->sp_timeout_ns = to_ns(a->opt.setpoint_timeout);
    set_state(a, PA10_STATE_OPEN);
    a->flag = 0;
    a->fault.axis = -1;
    a->req.result = PA10_OK;
    return PA10_OK;
}

int pa10_close(pa10_t *a)
{
    if (!a)
        return PA10_EINVAL;
    if (a->magic != ARM_MAGIC)
        return PA10_OK; /* never opened, or refused: nothing to close, nothing written */
    if (a->state != PA10_STATE_CLOSED && a->state != PA10_STATE_ENDED && a->ops)
        a->ops->close(a->tstate);
    set_state(a, PA10_STATE_CLOSED);
    a->req.op = PA10_OP_NONE;
    return PA10_OK;
}

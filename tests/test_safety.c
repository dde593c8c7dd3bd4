/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Randomized safety test of the limit checker (src/limits.c) against the
 * cabinet model (src/sim.c) with its worst plausible parameters: 20 ms
 * speed lag, cabinet acceleration 1.5x the table, 6 ms watchdog, 30 ms
 * brake-engage delay, weakest brakes.
 *
 * Host and model run in lock step at 1 kHz through the codec, as a host
 * program would: encode a C with the checker's counts, let the model handle
 * it, decode the reply's angles, advance the model 1 ms. The promise of
 * docs/limits.md is asserted on every cycle:
 *   - while the link works, neither the commanded angle (measured angle +
 *     command * period) nor the measured angle nor the model's true angle
 *     crosses a software limit, and the model never sets a limit bit nor
 *     raises any alarm;
 *   - when the link is lost, the watchdog trips and every joint stops
 *     before its servo limit;
 *   - a joint started beyond its software limit only moves back toward its
 *     range.
 *
 * Fixed seeds; PA10_SAFETY_CYCLES overrides the length of the random run
 * (default 1,000,000 cycles; a smaller number for valgrind).
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <pa10/error.h>
#include <pa10/joints.h>
#include <pa10/limits.h>
#include <pa10/proto.h>
#include <pa10/sim.h>

#define PERIOD 0.001
#define DEFAULT_RANDOM_CYCLES 1000000L
/* rad: a measured angle is known to half a count; the measured speed to
 * half a speed count, and the servo's lag moves the speed a little beyond
 * the two the prediction spans: 0.5 urad more (measured: 0.19 urad) */
#define BOUNDS_TOL (3.14159265358979323846 / PA10_ANGLE_COUNTS_PER_REV + 0.5e-6)

/* ---- totals for the summary line --------------------------------------- */

static unsigned long long total_cycles;
static unsigned long link_trials;
static double closest_soft = 1e9;  /* smallest soft_limit - |true angle| seen, rad */
static double closest_servo = 1e9; /* smallest servo_limit - |true angle| after link loss */

/* ---- deterministic random numbers (xorshift64*) ------------------------ */

typedef struct rng {
    uint64_t s;
} rng_t;

static uint64_t rng_next(rng_t *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return r->s * 2685821657736338717ull;
}

/* Uniform in [0, 1). */
static double rng_unit(rng_t *r)
{
    return (double)(rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

/* Uniform integer in [0, n). */
static unsigned rng_below(rng_t *r, unsigned n)
{
    return (unsigned)(rng_unit(r) * (double)n);
}

/* ---- the rig: checker + codec + model ---------------------------------- */

typedef struct rig {
    pa10_sim_t sim;
    pa10_joint_table_t t;
    pa10_limit_params_t p;
    pa10_limit_counters_t cnt;
    double prev[PA10_AXES];  /* command sent last cycle, rad/s */
    double meas[PA10_AXES];  /* angles from the last reply, rad */
    uint8_t seq;
    int last_rc;             /* pa10_limit_check's result, last cycle */
    double cmd[PA10_AXES];   /* command sent this cycle, rad/s */
    double cmd_from[PA10_AXES]; /* the measured angle it was computed from */
    /* the host's ride-through of missing replies (rig_cycle_host) */
    double speed[PA10_AXES];    /* speeds from the last reply, rad/s */
    double lo[PA10_AXES], hi[PA10_AXES]; /* angle bounds: measured, or predicted */
    unsigned missing;           /* replies missing in a row */
    pa10_limit_guard_t guard;
} rig_t;

static void fail_at(const rig_t *r, unsigned axis, const char *what, double value, int line)
{
    print_error("line %d: cycle %llu (model t=%.4f s), axis %s: %s (%.9g)\n", line,
                (unsigned long long)total_cycles, r->sim.time, r->t.joint[axis].name, what,
                value);
    fail();
}
#define FAIL_AT(r, i, what, v) fail_at((r), (i), (what), (v), __LINE__)

/* The C command of the next exchange: `word` and counts[i] on every axis. */
static void encode_next(const rig_t *r, uint16_t word, const int16_t counts[PA10_AXES],
                        uint8_t buf[PA10_LEN_C])
{
    pa10_cmd_c_t c;
    memset(&c, 0, sizeof c);
    c.seq = r->seq;
    for (unsigned i = 0; i < PA10_AXES; i++) {
        c.axis[i].word = word;
        c.axis[i].speed = counts[i];
    }
    assert_int_equal(pa10_encode_c(buf, PA10_LEN_C, &c), PA10_LEN_C);
}

/* Send one C to the model and let its reply be lost (`tx`: the command too). */
static void exchange_lost(rig_t *r, const int16_t counts[PA10_AXES], bool tx)
{
    uint8_t buf[PA10_LEN_C], reply[PA10_LEN_C_REPLY_EXT];
    encode_next(r, PA10_WORD_VELOCITY, counts, buf);
    if (!tx)
        assert_int_equal(pa10_sim_handle(&r->sim, buf, sizeof buf, reply, sizeof reply),
                         PA10_LEN_C_REPLY);
    r->seq = (uint8_t)((r->seq + 1u) & PA10_SEQ_MAX);
}

/* Send one C and read its reply: angles into r->meas, status checked. */
static void exchange(rig_t *r, uint16_t word, const int16_t counts[PA10_AXES], bool check_status)
{
    uint8_t buf[PA10_LEN_C], reply[PA10_LEN_C_REPLY_EXT];
    encode_next(r, word, counts, buf);
    int n = pa10_sim_handle(&r->sim, buf, sizeof buf, reply, sizeof reply);
    assert_int_equal(n, PA10_LEN_C_REPLY);
    pa10_reply_c_t rep;
    assert_int_equal(pa10_decode_c_reply(reply, (size_t)n, r->seq, &rep), 0);
    for (unsigned i = 0; i < PA10_AXES; i++) {
        r->meas[i] = pa10_counts_to_angle(rep.axis[i].angle);
        r->speed[i] = pa10_counts_to_speed(rep.axis[i].speed);
        r->lo[i] = r->hi[i] = r->meas[i];
        if (!check_status || !r->t.joint[i].used)
            continue;
        uint16_t st = rep.axis[i].status;
        if (st & (PA10_AX_LIMIT_POS | PA10_AX_LIMIT_NEG))
            FAIL_AT(r, i, "limit bit set", st);
        if (PA10_ALARM_CODE(st) != 0)
            FAIL_AT(r, i, "axis alarm", PA10_ALARM_CODE(st));
        if (st & (PA10_AX_UNCONTROLLABLE | PA10_AX_SERVO_OFF))
            FAIL_AT(r, i, "servo off or uncontrollable", st);
    }
    if (check_status && PA10_ALARM_CODE(rep.cpu_status) != 0)
        FAIL_AT(r, 0, "comm-CPU alarm", PA10_ALARM_CODE(rep.cpu_status));
    r->seq = (uint8_t)((r->seq + 1u) & PA10_SEQ_MAX);
}

/* Bring a fresh model into control mode: S, then one C holding (servo on,
 * brakes on, speed 0) to read the angles, as a host does before moving. */
static void rig_init(rig_t *r, pa10_variant_t variant, const pa10_sim_start_t *start)
{
    memset(r, 0, sizeof *r);
    pa10_sim_params_t sp;
    assert_int_equal(pa10_sim_params_worst(&sp, variant), 0);
    assert_int_equal(pa10_sim_init(&r->sim, &sp, start), 0);
    assert_int_equal(pa10_joints_default(&r->t, variant), 0);
    assert_int_equal(pa10_limit_params_default(&r->p, PERIOD), 0);

    uint8_t buf[PA10_LEN_SHORT], reply[PA10_LEN_C_REPLY_EXT];
    assert_int_equal(pa10_encode_short(buf, sizeof buf, r->seq, PA10_CMD_START), PA10_LEN_SHORT);
    assert_int_equal(pa10_sim_handle(&r->sim, buf, sizeof buf, reply, sizeof reply),
                     PA10_LEN_SHORT);
    r->seq = (uint8_t)((r->seq + 1u) & PA10_SEQ_MAX);
    pa10_sim_state_t st;
    assert_int_equal(pa10_sim_get_state(&r->sim, &st), 0);
    assert_int_equal(st.mode, PA10_SIM_CONTROL);

    const int16_t zero[PA10_AXES] = {0};
    exchange(r, PA10_WORD_HOLD, zero, false);
    assert_int_equal(pa10_sim_advance(&r->sim, PERIOD), 0);
    total_cycles++;
}

/* The model's true state, checked: control mode, no alarm, and (when
 * `in_range`) every used joint within its software limits. */
static void check_model(rig_t *r, bool in_range)
{
    pa10_sim_state_t st;
    assert_int_equal(pa10_sim_get_state(&r->sim, &st), 0);
    if (st.mode != PA10_SIM_CONTROL)
        FAIL_AT(r, 0, "model left control mode", st.mode);
    if (st.cpu_alarm != 0)
        FAIL_AT(r, 0, "comm-CPU alarm", st.cpu_alarm);
    for (unsigned i = 0; i < PA10_AXES; i++) {
        if (!r->t.joint[i].used)
            continue;
        if (st.axis[i].alarm != 0)
            FAIL_AT(r, i, "axis alarm in the model", st.axis[i].alarm);
        if (!in_range)
            continue;
        double margin = r->t.joint[i].soft_limit - fabs(st.axis[i].angle);
        if (margin < closest_soft)
            closest_soft = margin;
        if (margin < 0.0)
            FAIL_AT(r, i, "true angle crossed the software limit by (rad)", -margin);
    }
}

/*
 * One host cycle at 1 kHz: checker, C command, reply, model advance. With
 * `in_range` the commanded and true angles must stay within the software
 * limits.
 */
static void rig_cycle(rig_t *r, const double sp[PA10_AXES], bool in_range)
{
    int16_t counts[PA10_AXES];
    int rc = pa10_limit_check(&r->t, &r->p, r->prev, r->meas, sp, r->cmd, counts, &r->cnt);
    r->last_rc = rc;
    if (rc != 0 && rc != PA10_ENONFINITE)
        FAIL_AT(r, 0, "pa10_limit_check failed", rc);
    for (unsigned i = 0; i < PA10_AXES; i++) {
        r->cmd_from[i] = r->meas[i];
        if (!in_range)
            continue;
        double commanded = r->meas[i] + r->cmd[i] * PERIOD;
        if (fabs(commanded) > r->t.joint[i].soft_limit)
            FAIL_AT(r, i, "commanded angle crossed the software limit (rad)", commanded);
    }
    exchange(r, PA10_WORD_VELOCITY, counts, true);
    for (unsigned i = 0; in_range && i < PA10_AXES; i++) {
        if (fabs(r->meas[i]) > r->t.joint[i].soft_limit)
            FAIL_AT(r, i, "measured angle crossed the software limit (rad)", r->meas[i]);
    }
    memcpy(r->prev, r->cmd, sizeof r->prev);
    assert_int_equal(pa10_sim_advance(&r->sim, PERIOD), 0);
    total_cycles++;
    check_model(r, in_range);
}

static double worst_outside; /* largest distance of a true angle outside its predicted bounds */

/* The prediction is honest: the angle a lost reply would have carried (the
 * model's true angle when it answered) lies within the predicted bounds,
 * give or take BOUNDS_TOL. */
static void check_bounds(const rig_t *r)
{
    pa10_sim_state_t st;
    assert_int_equal(pa10_sim_get_state(&r->sim, &st), 0);
    for (unsigned i = 0; i < PA10_AXES; i++) {
        const double a = st.axis[i].angle;
        const double out = a > r->hi[i] ? a - r->hi[i] : a < r->lo[i] ? r->lo[i] - a : 0.0;
        if (out > worst_outside)
            worst_outside = out;
        if (out > BOUNDS_TOL)
            FAIL_AT(r, i, "true angle outside the predicted bounds (rad)", out);
    }
}

/*
 * One host cycle as src/arm.c runs it, with the reply lost when `drop`
 * (and the command too when `tx`): the checker works on the angle bounds
 * (measured, or predicted from the last measured angle and the commands
 * since: pa10_limit_predict), with the setpoint at zero while a reply is
 * known to be missing. The bounds' commanded angles and the true angle
 * must stay within the software limits.
 */
static void rig_cycle_host(rig_t *r, const double sp[PA10_AXES], bool drop, bool tx)
{
    static const double zero[PA10_AXES];
    int16_t counts[PA10_AXES];
    int rc = pa10_limit_check_guarded(&r->guard, &r->t, &r->p, r->prev, r->lo, r->hi,
                                      r->missing ? zero : sp, r->cmd, counts, &r->cnt);
    r->last_rc = rc;
    if (rc != 0 && rc != PA10_ENONFINITE)
        FAIL_AT(r, 0, "pa10_limit_check_guarded failed", rc);
    for (unsigned i = 0; i < PA10_AXES; i++) {
        const double soft = r->t.joint[i].soft_limit;
        if (r->hi[i] + r->cmd[i] * PERIOD > soft && r->cmd[i] > 0.0)
            FAIL_AT(r, i, "commanded upper bound crossed the software limit", r->hi[i]);
        if (r->lo[i] + r->cmd[i] * PERIOD < -soft && r->cmd[i] < 0.0)
            FAIL_AT(r, i, "commanded lower bound crossed the software limit", r->lo[i]);
    }
    if (drop) {
        exchange_lost(r, counts, tx);
        pa10_limit_predict(&r->p, r->lo, r->hi, r->speed, r->prev);
        r->missing++;
        check_bounds(r);
    } else {
        exchange(r, PA10_WORD_VELOCITY, counts, true);
        r->missing = 0;
        for (unsigned i = 0; i < PA10_AXES; i++) {
            if (fabs(r->meas[i]) > r->t.joint[i].soft_limit)
                FAIL_AT(r, i, "measured angle crossed the software limit (rad)", r->meas[i]);
        }
    }
    memcpy(r->prev, r->cmd, sizeof r->prev);
    assert_int_equal(pa10_sim_advance(&r->sim, PERIOD), 0);
    total_cycles++;
    check_model(r, true);
}

/* ---- setpoint generator ------------------------------------------------- */

typedef enum sp_mode {
    SP_TOWARD_POS,  /* full speed (or beyond) toward the positive limit */
    SP_TOWARD_NEG,  /* ... the negative limit */
    SP_RANDOM,      /* a new random value every cycle, up to 2x max speed */
    SP_REVERSALS,   /* full speed, sign flipped at random moments */
    SP_CONSTANT,    /* one random value held, possibly beyond max speed */
    SP_ZERO,        /* stop */
    SP_MODES
} sp_mode_t;

typedef struct sp_gen {
    rng_t rng;
    sp_mode_t mode[PA10_AXES];
    long left[PA10_AXES];
    double value[PA10_AXES];
} sp_gen_t;

static void gen_pick(sp_gen_t *g, const pa10_joint_table_t *t, unsigned i)
{
    double m = t->joint[i].max_speed;
    /* Runs toward a limit are the most frequent and the longest: long
     * enough to cross the whole range at full speed and sit at the limit. */
    unsigned k = rng_below(&g->rng, 10);
    g->mode[i] = k < 3 ? SP_TOWARD_POS : k < 6 ? SP_TOWARD_NEG : (sp_mode_t)(k - 4);
    if (g->mode[i] >= SP_MODES)
        g->mode[i] = SP_ZERO;
    switch (g->mode[i]) {
    case SP_TOWARD_POS:
    case SP_TOWARD_NEG:
        g->left[i] = 500 + (long)rng_below(&g->rng, 9000);
        g->value[i] = m * (rng_below(&g->rng, 2) ? 1.0 : 1.0 + 2.0 * rng_unit(&g->rng));
        if (g->mode[i] == SP_TOWARD_NEG)
            g->value[i] = -g->value[i];
        break;
    case SP_CONSTANT:
        g->left[i] = 1 + (long)rng_below(&g->rng, 3000);
        g->value[i] = (2.0 * rng_unit(&g->rng) - 1.0) * 2.0 * m;
        break;
    case SP_REVERSALS:
        g->left[i] = 200 + (long)rng_below(&g->rng, 4000);
        g->value[i] = rng_below(&g->rng, 2) ? m : -m;
        break;
    default:
        g->left[i] = 1 + (long)rng_below(&g->rng, 1500);
        g->value[i] = 0.0;
        break;
    }
}

static void gen_next(sp_gen_t *g, const pa10_joint_table_t *t, double sp[PA10_AXES])
{
    for (unsigned i = 0; i < PA10_AXES; i++) {
        if (g->left[i]-- <= 0)
            gen_pick(g, t, i);
        double m = t->joint[i].max_speed;
        switch (g->mode[i]) {
        case SP_RANDOM:
            sp[i] = (2.0 * rng_unit(&g->rng) - 1.0) * 2.0 * m;
            break;
        case SP_REVERSALS:
            if (rng_below(&g->rng, 300) == 0)
                g->value[i] = -g->value[i];
            sp[i] = g->value[i];
            break;
        default:
            sp[i] = g->value[i];
            break;
        }
    }
    /* Now and then a non-finite value in one axis: the checker rejects the
     * whole vector and decelerates. */
    if (rng_below(&g->rng, 20000) == 0) {
        static const double bad[3] = {NAN, INFINITY, -INFINITY};
        sp[rng_below(&g->rng, PA10_AXES)] = bad[rng_below(&g->rng, 3)];
    }
}

static long random_cycles(void)
{
    const char *e = getenv("PA10_SAFETY_CYCLES");
    if (e == NULL || *e == '\0')
        return DEFAULT_RANDOM_CYCLES;
    char *end = NULL;
    long n = strtol(e, &end, 10);
    if (end == e || *end != '\0' || n < 1)
        return DEFAULT_RANDOM_CYCLES;
    return n;
}

/* ---- tests -------------------------------------------------------------- */

/* Every joint at once, full speed (and far beyond) toward each limit, long
 * enough to arrive and sit there; then back the other way. */
static void test_full_speed_runs(void **state)
{
    (void)state;
    rig_t r;
    rig_init(&r, PA10_VARIANT_7C, NULL);
    static const double factor[] = {1.0, -1.0, 3.0, -3.0, 1.0};
    for (size_t k = 0; k < sizeof factor / sizeof factor[0]; k++) {
        double sp[PA10_AXES];
        for (unsigned i = 0; i < PA10_AXES; i++)
            sp[i] = factor[k] * r.t.joint[i].max_speed;
        /* S1 needs 6.2 s to cross its whole range at 1 rad/s. */
        for (int n = 0; n < 8000; n++)
            rig_cycle(&r, sp, true);
        /* Every joint ended parked at its limit, within a few mrad. */
        pa10_sim_state_t st;
        assert_int_equal(pa10_sim_get_state(&r.sim, &st), 0);
        for (unsigned i = 0; i < PA10_AXES; i++) {
            double dist = r.t.joint[i].soft_limit - (factor[k] > 0 ? 1.0 : -1.0) * st.axis[i].angle;
            if (!(dist >= 0.0 && dist < 0.005))
                FAIL_AT(&r, i, "not parked near the limit (distance, rad)", dist);
        }
    }
}

/* The long random run: every kind of setpoint on every axis at once. */
static void test_random_run(void **state)
{
    (void)state;
    rig_t r;
    rig_init(&r, PA10_VARIANT_7C, NULL);
    sp_gen_t g;
    memset(&g, 0, sizeof g);
    g.rng.s = 0x9E3779B97F4A7C15ull;
    long n = random_cycles();
    unsigned long rejected = 0;
    for (long k = 0; k < n; k++) {
        double sp[PA10_AXES];
        gen_next(&g, &r.t, sp);
        rig_cycle(&r, sp, true);
        if (r.last_rc == PA10_ENONFINITE)
            rejected++;
    }
    /* The run did reach the limits: the braking stage acted on every axis. */
    for (unsigned i = 0; i < PA10_AXES; i++) {
        if (n >= 100000 && r.cnt.n[i][PA10_CLAMP_BRAKE] == 0)
            FAIL_AT(&r, i, "braking stage never acted", 0);
    }
    if (n >= 100000)
        assert_true(rejected > 0);
}

/* A PA10-6C: the same promise, and S3 never moves. */
static void test_random_run_6c(void **state)
{
    (void)state;
    rig_t r;
    rig_init(&r, PA10_VARIANT_6C, NULL);
    sp_gen_t g;
    memset(&g, 0, sizeof g);
    g.rng.s = 0x6C6C6C6C12345678ull;
    long n = random_cycles() / 10;
    for (long k = 0; k < n; k++) {
        double sp[PA10_AXES];
        gen_next(&g, &r.t, sp);
        rig_cycle(&r, sp, true);
        if (r.cmd[2] != 0.0)
            FAIL_AT(&r, 2, "unused S3 commanded", r.cmd[2]);
    }
    pa10_sim_state_t st;
    assert_int_equal(pa10_sim_get_state(&r.sim, &st), 0);
    assert_true(st.axis[2].angle == 0.0);
}

/*
 * After the link is lost: advance the model without commands. The watchdog
 * must trip and every joint must come to rest before its servo limit, with
 * no limit bit and no mechanical-limit alarm.
 */
static void lose_link(rig_t *r)
{
    pa10_sim_state_t st;
    link_trials++;
    for (int n = 0; n < 1500; n++) {
        assert_int_equal(pa10_sim_advance(&r->sim, PERIOD), 0);
        total_cycles++;
        assert_int_equal(pa10_sim_get_state(&r->sim, &st), 0);
        for (unsigned i = 0; i < PA10_AXES; i++) {
            if (!r->t.joint[i].used)
                continue;
            double margin = r->t.joint[i].servo_limit - fabs(st.axis[i].angle);
            if (margin < closest_servo)
                closest_servo = margin;
            if (margin <= 0.0)
                FAIL_AT(r, i, "reached the servo limit after link loss (rad)", -margin);
            if (st.axis[i].status & (PA10_AX_LIMIT_POS | PA10_AX_LIMIT_NEG))
                FAIL_AT(r, i, "limit bit after link loss", st.axis[i].status);
            if (st.axis[i].alarm == PA10_ALARM_POSITION_LIMIT ||
                st.axis[i].alarm == PA10_ALARM_OVER_VELOCITY)
                FAIL_AT(r, i, "alarm after link loss", st.axis[i].alarm);
        }
    }
    assert_true(st.watchdog_trips >= 1);
    assert_int_equal(st.mode, PA10_SIM_STOP);
    for (unsigned i = 0; i < PA10_AXES; i++) {
        if (!r->t.joint[i].used)
            continue;
        if (st.axis[i].speed != 0.0 || !st.axis[i].brake_engaged)
            FAIL_AT(r, i, "not braked to rest 1.5 s after link loss (speed)", st.axis[i].speed);
    }
}

/* Link lost while one joint runs at full speed toward a limit, at moments
 * spread over the whole approach (cruise, braking, parked). */
static void test_link_loss_toward_limit(void **state)
{
    (void)state;
    rng_t rng = {0xD1B54A32D192ED03ull};
    for (unsigned axis = 0; axis < PA10_AXES; axis++) {
        for (int dir = -1; dir <= 1; dir += 2) {
            /* Start where full speed is reached well before braking must
             * begin: 3 v²/a from the limit, or the far limit. */
            const pa10_joint_table_t *t = NULL;
            pa10_joint_table_t tab;
            assert_int_equal(pa10_joints_default(&tab, PA10_VARIANT_7C), 0);
            t = &tab;
            double v = t->joint[axis].max_speed, a = t->joint[axis].max_accel;
            double soft = t->joint[axis].soft_limit;
            double from = soft - 3.0 * v * v / a;
            if (from < -soft + 0.05)
                from = -soft + 0.05;
            pa10_sim_start_t start;
            memset(&start, 0, sizeof start);
            start.angle[axis] = dir * from;
            /* The approach takes at most (soft - from)/v + 2 v/a seconds; parked after that. */
            int approach = (int)(((soft - from) / v + 2.0 * v / a) / PERIOD);
            for (int trial = 0; trial < 12; trial++) {
                int cut = trial == 11 ? approach + 200 : (int)rng_below(&rng, (unsigned)approach);
                rig_t r;
                rig_init(&r, PA10_VARIANT_7C, &start);
                double sp[PA10_AXES] = {0};
                sp[axis] = dir * v * (trial % 2 ? 1.0 : 2.0);
                for (int n = 0; n < cut; n++)
                    rig_cycle(&r, sp, true);
                lose_link(&r);
            }
        }
    }
}

/* Link lost at random moments of a random run on every axis. */
static void test_link_loss_random(void **state)
{
    (void)state;
    sp_gen_t g;
    memset(&g, 0, sizeof g);
    g.rng.s = 0x2545F4914F6CDD1Dull;
    for (int trial = 0; trial < 60; trial++) {
        rig_t r;
        rig_init(&r, PA10_VARIANT_7C, NULL);
        int cut = 1 + (int)rng_below(&g.rng, 6000);
        for (int n = 0; n < cut; n++) {
            double sp[PA10_AXES];
            gen_next(&g, &r.t, sp);
            rig_cycle(&r, sp, true);
        }
        lose_link(&r);
    }
}

/* Add a rig's braking-stage clamps per axis to `sum` (a rig starts its counters afresh). */
static void add_brake_clamps(unsigned long sum[PA10_AXES], const rig_t *r)
{
    for (unsigned i = 0; i < PA10_AXES; i++)
        sum[i] += r->cnt.n[i][PA10_CLAMP_BRAKE];
}

/*
 * The random run with windows of missing replies: now and then 1 to 5
 * replies in a row are lost (a third of the windows of up to 4 lose the
 * commands too, shorter than the cabinet's watchdog), ridden through on
 * predicted angles; one window in eight lasts the link timeout (6 ms: 6
 * cycles), and the host declares the link lost: it sends nothing more, the
 * watchdog must stop every joint before its servo limit; then a fresh rig
 * goes on.
 */
static void test_random_run_gaps(void **state)
{
    (void)state;
    pa10_limit_params_t p;
    assert_int_equal(pa10_limit_params_default(&p, PERIOD), 0);
    const unsigned lost_after = (unsigned)ceil(p.link_timeout / PERIOD - 1e-9);
    assert_int_equal(lost_after, 6);
    rig_t r;
    rig_init(&r, PA10_VARIANT_7C, NULL);
    sp_gen_t g;
    memset(&g, 0, sizeof g);
    g.rng.s = 0x51A9E7C3D2B14F6Bull;
    long n = random_cycles() / 2;
    unsigned gap = 0, windows = 0, long_windows = 0;
    unsigned long ridden = 0, braked[PA10_AXES] = {0};
    bool tx = false;
    for (long k = 0; k < n; k++) {
        if (gap == 0 && rng_below(&g.rng, 300) == 0) {
            windows++;
            gap = rng_below(&g.rng, 8) == 0 ? lost_after : 1 + rng_below(&g.rng, lost_after - 1);
            /* commands lost for 5 ms or more trip the cabinet's watchdog
             * (it stops the arm itself): a window that loses them is shorter */
            tx = gap < lost_after - 1 && rng_below(&g.rng, 3) == 0;
        }
        double sp[PA10_AXES];
        gen_next(&g, &r.t, sp);
        rig_cycle_host(&r, sp, gap > 0, tx);
        if (gap > 0 && --gap == 0 && r.missing < lost_after)
            ridden += r.missing;
        if (r.missing >= lost_after) {
            long_windows++;
            lose_link(&r);
            add_brake_clamps(braked, &r);
            rig_init(&r, PA10_VARIANT_7C, NULL);
        }
    }
    add_brake_clamps(braked, &r);
    for (unsigned i = 0; i < PA10_AXES; i++) {
        if (n >= 100000 && braked[i] == 0) /* over every rig of the run */
            FAIL_AT(&r, i, "braking stage never acted", 0);
    }
    if (n >= 100000)
        assert_true(windows > 100 && long_windows > 5 && ridden > 100);
    printf("safety: %u windows of missing replies (%lu replies ridden through, %u link losses); "
           "true angle at most %.2f urad outside the predicted bounds\n",
           windows, ridden, long_windows, worst_outside * 1e6);
}

/*
 * A joint started beyond its software limit (within its servo limit) may
 * only move back toward its range, at most at a quarter of its speed; once
 * back in range the usual promise holds.
 */
static void test_start_beyond_soft_limit(void **state)
{
    (void)state;
    pa10_joint_table_t tab;
    assert_int_equal(pa10_joints_default(&tab, PA10_VARIANT_7C), 0);
    sp_gen_t g;
    memset(&g, 0, sizeof g);
    g.rng.s = 0xB5AD4ECEDA1CE2A9ull;
    for (int trial = 0; trial < 8; trial++) {
        pa10_sim_start_t start;
        memset(&start, 0, sizeof start);
        int sign[PA10_AXES];
        for (unsigned i = 0; i < PA10_AXES; i++) {
            const pa10_joint_t *j = &tab.joint[i];
            sign[i] = ((unsigned)trial + i) % 2 ? 1 : -1;
            /* 10 % to 90 % of the way from the software to the servo limit. */
            double beyond = (0.1 + 0.8 * rng_unit(&g.rng)) * (j->servo_limit - j->soft_limit);
            start.angle[i] = sign[i] * (j->soft_limit + beyond);
        }
        rig_t r;
        rig_init(&r, PA10_VARIANT_7C, &start);
        double was[PA10_AXES];
        bool back[PA10_AXES] = {false};
        memcpy(was, start.angle, sizeof was);
        /* 0.5 s outward at twice full speed, 3 s of random setpoints, then
         * inward until every joint is back, then 10 s of random setpoints
         * with the full promise. */
        int n_back = -1;
        for (int n = 0; n < 30000; n++) {
            double sp[PA10_AXES];
            gen_next(&g, &r.t, sp);
            bool all_back = n_back >= 0;
            if (n < 500 || (n >= 3500 && !all_back)) {
                double dir = n < 500 ? 1.0 : -1.0;
                for (unsigned i = 0; i < PA10_AXES; i++)
                    sp[i] = dir * sign[i] * 2.0 * r.t.joint[i].max_speed;
            }
            if (all_back && n > n_back + 10000)
                break;
            rig_cycle(&r, sp, all_back);
            pa10_sim_state_t st;
            assert_int_equal(pa10_sim_get_state(&r.sim, &st), 0);
            bool now_back = true;
            for (unsigned i = 0; i < PA10_AXES; i++) {
                const pa10_joint_t *j = &r.t.joint[i];
                if (fabs(r.cmd_from[i]) >= j->soft_limit) {
                    /* Measured beyond: the command points inward, <= 25 %. */
                    double inward = -sign[i] * r.cmd[i];
                    if (inward < 0.0)
                        FAIL_AT(&r, i, "outward command beyond the limit", r.cmd[i]);
                    if (inward > 0.25 * j->max_speed + 1e-12)
                        FAIL_AT(&r, i, "return faster than a quarter speed", r.cmd[i]);
                }
                double a = st.axis[i].angle;
                if (!back[i]) {
                    /* Beyond the limit the joint never moves outward. */
                    if (sign[i] * a > sign[i] * was[i])
                        FAIL_AT(&r, i, "moved outward beyond the limit (rad)", a - was[i]);
                    was[i] = a;
                    if (fabs(a) < j->soft_limit)
                        back[i] = true;
                } else if (fabs(a) > j->soft_limit) {
                    FAIL_AT(&r, i, "crossed the software limit again", a);
                }
                now_back = now_back && back[i];
            }
            if (now_back && n_back < 0)
                n_back = n;
            /* Driven inward from 3.5 s on, every joint is back within 1 s. */
            if (n == 4500 && n_back < 0)
                FAIL_AT(&r, 0, "joints not back in range 1 s after driven inward", n);
        }
        assert_true(n_back >= 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_full_speed_runs),
        cmocka_unit_test(test_random_run),
        cmocka_unit_test(test_random_run_6c),
        cmocka_unit_test(test_random_run_gaps),
        cmocka_unit_test(test_link_loss_toward_limit),
        cmocka_unit_test(test_link_loss_random),
        cmocka_unit_test(test_start_beyond_soft_limit),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    printf("safety: %llu simulated cycles at 1 kHz, %lu link-loss trials; closest approach "
           "%.1f urad to a software limit, %.2f mrad to a servo limit after link loss\n",
           total_cycles, link_trials, closest_soft * 1e6, closest_servo * 1e3);
    fflush(stdout);
    return rc;
}

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10: the simulated PA10 servo-driver cabinet.
 *
 * A deterministic model behind the protocol codec. docs/simulator.md
 * describes every behaviour and parameter; the comments here say where each
 * one lives. Time advances only through pa10_sim_advance(), in equal
 * sub-steps of at most p.step (semi-implicit Euler). No clock, no
 * allocation, no global mutable state.
 */
#include <pa10/sim.h>

#include "sim_internal.h"
#include "units.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* Tolerance for comparing accumulated sub-step times with a threshold, so
 * that twenty steps of 0.5 ms count as 10 ms. */
#define SIM_TEPS 1e-9
/* The cycle's path in one function, whatever the compiler would choose. */
#if defined(__GNUC__)
#define SIM_ALWAYS_INLINE __attribute__((always_inline))
#else
#define SIM_ALWAYS_INLINE
#endif
/* advance_steady's relative margin for rounding on its bounds */
#define STEADY_MARGIN (1.0 + 1e-9)

/* Largest number of sub-steps one pa10_sim_advance() call may take. */
#define SIM_MAX_STEPS 4.0e9

#define SIM_SWITCHES 4


/*
 * Switch polarity, in this one place. `on` is the input as the API names it
 * (pressed, held, closed, tripped); the comm-CPU status bit is set while the
 * input is on, as driver A names the bits: the emergency-stop chain and the
 * limit-switch chain are normally closed, so "pressed"/"tripped" reports
 * "open"; the dead-man and teaching switches report "closed" while held.
 *
 * alarm:       comm-CPU alarm latched when the switch reaches its alarm
 *              state (0: status only).
 * alarm_when:  the input value that is the alarm state.
 * monitored:   the alarm needs dead-man monitoring (PA10_CW_DEADMAN in the
 *              trailing word of the last C) and control mode.
 */
typedef struct sim_switch_map {
    uint16_t cpu_bit;
    uint8_t alarm;
    bool alarm_when;
    bool monitored;
} sim_switch_map_t;

static const sim_switch_map_t switch_map[SIM_SWITCHES] = {
    [PA10_SW_ESTOP] = {PA10_CPU_ESTOP_OPEN, PA10_CPU_ALARM_ESTOP, true, false},
    [PA10_SW_DEADMAN] = {PA10_CPU_DEADMAN_CLOSED, PA10_CPU_ALARM_DEADMAN, false, true},
    [PA10_SW_TEACH] = {PA10_CPU_TEACH_CLOSED, 0, false, false},
    [PA10_SW_LIMIT] = {PA10_CPU_LIMIT_OPEN, PA10_CPU_ALARM_LIMIT_SWITCH, true, false},
};

/* ---- parameters ----------------------------------------------------- */

static int fill_params(pa10_sim_params_t *p, pa10_variant_t variant, bool worst)
{
    if (!p)
        return PA10_EINVAL;
    memset(p, 0, sizeof *p);
    int rc = pa10_joints_default(&p->joints, variant);
    if (rc != 0)
        return rc;

    /* S1 S2 S3 E1 E2 W1 W2 */
    static const double decel_default[PA10_AXES] = {10, 10, 10, 20, 40, 40, 40};
    static const double decel_worst[PA10_AXES] = {5, 5, 5, 10, 20, 20, 20};
    static const double grav_accel[PA10_AXES] = {0, 4, 0, 6, 0, 0, 0};
    static const double grav_torque[PA10_AXES] = {0, 60, 0, 25, 0, 0, 0};
    static const double inertia[PA10_AXES] = {2.0, 2.0, 0.5, 0.5, 0.05, 0.05, 0.02};

    p->watchdog = 0.006; /* three cabinet cycles of 2 ms */
    p->step = 0.0005;
    for (unsigned i = 0; i < PA10_AXES; i++) {
        p->lag[i] = worst ? 0.020 : 0.005;
        p->accel[i] = (worst ? 1.5 : 4.0) * p->joints.joint[i].max_accel;
        p->brake_decel[i] = worst ? decel_worst[i] : decel_default[i];
        p->gravity_accel[i] = grav_accel[i];
        p->gravity_torque[i] = grav_torque[i];
        p->inertia[i] = inertia[i];
    }
    p->brake_engage_delay = worst ? 0.030 : 0.010;
    p->brake_release_delay = worst ? 0.050 : 0.010;
    p->overvel_ratio = 1.10;
    p->overvel_time = 0.010;
    p->veldev_threshold = 0.3;
    p->veldev_time = 0.1;
    p->gear_ratio = 50.0;
    p->friction = 0.5;
    p->extended_reply = false;
    p->axis_base = 1;
    return 0;
}

PA10_API int pa10_sim_params_default(pa10_sim_params_t *p, pa10_variant_t variant)
{
    return fill_params(p, variant, false);
}

PA10_API int pa10_sim_params_worst(pa10_sim_params_t *p, pa10_variant_t variant)
{
    return fill_params(p, variant, true);
}

static bool pos_finite(double x)
{
    return isfinite(x) && x > 0.0;
}

static bool nonneg_finite(double x)
{
    return isfinite(x) && x >= 0.0;
}

static bool params_valid(const pa10_sim_params_t *p)
{
    if (!pos_finite(p->watchdog) || !pos_finite(p->step) ||
        !nonneg_finite(p->brake_engage_delay) || !nonneg_finite(p->brake_release_delay) ||
        !pos_finite(p->overvel_ratio) || !nonneg_finite(p->overvel_time) ||
        !pos_finite(p->veldev_threshold) || !nonneg_finite(p->veldev_time) ||
        !pos_finite(p->gear_ratio) || !nonneg_finite(p->friction) || p->axis_base > 1)
        return false;
    for (unsigned i = 0; i < PA10_AXES; i++) {
        const pa10_joint_t *j = &p->joints.joint[i];
        if (!pos_finite(j->mech_limit) || !pos_finite(j->servo_limit) ||
            j->servo_limit > j->mech_limit || !pos_finite(j->max_speed) ||
            !pos_finite(j->rated_torque))
            return false;
        if (!nonneg_finite(p->lag[i]) || !pos_finite(p->accel[i]) ||
            !pos_finite(p->brake_decel[i]) || !isfinite(p->gravity_accel[i]) ||
            !isfinite(p->gravity_torque[i]) || !pos_finite(p->inertia[i]))
            return false;
    }
    return true;
}

/* ---- small helpers -------------------------------------------------- */

static bool used(const pa10_sim_t *s, unsigned i)
{
    return s->p.joints.joint[i].used;
}

/* Gravity torque on joint i at angle a, N·m at the joint, positive in the
 * direction of increasing angle (away from upright, as the sag). */
static double gravity_torque(const pa10_sim_t *s, unsigned i, double a)
{
    const double g = s->p.gravity_torque[i];
    return g == 0.0 ? 0.0 : g * sin(a); /* most joints carry no gravity load: no sin() */
}

/* Motor torque of used axis i, N·m at the motor, with sin_a the sine of
 * its angle (read only in speed mode under a gravity load): the torque
 * command in torque mode, the hold against gravity in speed mode, nothing
 * with the servo off. */
static inline double motor_torque_at(const pa10_sim_t *s, unsigned i, double sin_a)
{
    const pa10_sim_joint_t *j = &s->j[i];
    if (!j->servo_on)
        return 0.0;
    if (j->act_word & PA10_CW_TORQUE)
        return units_counts_to_torque(j->act_torque, s->p.joints.joint[i].rated_torque);
    const double g = s->p.gravity_torque[i];
    return g == 0.0 ? 0.0 : -(g * sin_a) / s->p.gear_ratio;
}

/* Motor torque reported, N·m at the motor. */
static double motor_torque(const pa10_sim_t *s, unsigned i)
{
    return used(s, i) ? motor_torque_at(s, i, sin(s->j[i].angle)) : 0.0;
}

static bool any_servo_on(const pa10_sim_t *s)
{
    for (unsigned i = 0; i < PA10_AXES; i++)
        if (used(s, i) && s->j[i].servo_on)
            return true;
    return false;
}

/* The status word of used axis i. */
static inline uint16_t used_axis_status(const pa10_sim_t *s, unsigned i)
{
    const pa10_sim_joint_t *j = &s->j[i];
    unsigned w = 0;
    if (!j->servo_on)
        w |= PA10_AX_SERVO_OFF;
    double lim = s->p.joints.joint[i].servo_limit;
    if (fabs(j->angle) >= lim) { /* rare: one test in range */
        if (j->angle >= lim)
            w |= PA10_AX_LIMIT_POS;
        if (j->angle <= -lim)
            w |= PA10_AX_LIMIT_NEG;
    }
    return PA10_WITH_ALARM(w, j->alarm);
}

static uint16_t axis_status(const pa10_sim_t *s, unsigned i)
{
    return used(s, i) ? used_axis_status(s, i) : 0;
}

/* The comm-CPU status word, given whether any used axis has its servo on
 * (the 100 V supply): reply_c knows that from its own pass over the axes. */
static inline uint16_t cpu_status_with(const pa10_sim_t *s, bool servo_on)
{
    unsigned w = servo_on ? PA10_CPU_100V_ON : 0u;
    for (unsigned k = 0; k < SIM_SWITCHES; k++)
        if (s->sw[k])
            w |= switch_map[k].cpu_bit;
    return PA10_WITH_ALARM(w, s->cpu_alarm);
}

static uint16_t cpu_status(const pa10_sim_t *s)
{
    return cpu_status_with(s, any_servo_on(s));
}

static bool deadman_monitored(const pa10_sim_t *s)
{
    return (s->trailer & PA10_CW_DEADMAN) != 0;
}

/* Is the switch k in its alarm state now (the alarm's cause present)? */
static bool switch_cause(const pa10_sim_t *s, unsigned k)
{
    const sim_switch_map_t *m = &switch_map[k];
    if (m->alarm == 0 || s->sw[k] != m->alarm_when)
        return false;
    return !m->monitored || deadman_monitored(s);
}

/* Cause of a switch alarm code still present (false for other codes). */
static bool switch_code_cause(const pa10_sim_t *s, unsigned code)
{
    for (unsigned k = 0; k < SIM_SWITCHES; k++)
        if (switch_map[k].alarm != 0 && switch_map[k].alarm == code)
            return switch_cause(s, k);
    return false;
}

static bool axis_alarm_cause(const pa10_sim_t *s, unsigned i)
{
    const pa10_sim_joint_t *j = &s->j[i];
    if (j->alarm == PA10_ALARM_OVER_VELOCITY)
        return fabs(j->speed) > s->p.overvel_ratio * s->p.joints.joint[i].max_speed;
    return switch_code_cause(s, j->alarm);
}

static bool alarm_latched(const pa10_sim_t *s)
{
    if (s->cpu_alarm != 0)
        return true;
    for (unsigned i = 0; i < PA10_AXES; i++)
        if (used(s, i) && s->j[i].alarm != 0)
            return true;
    return false;
}

/*
 * Leave for stop mode: brakes commanded on on every used axis. With
 * drop_now the servo goes off at once; otherwise (watchdog trip) the servo
 * keeps following its last command until its brake holds.
 */
static void enter_stop(pa10_sim_t *s, bool drop_now)
{
    s->mode = PA10_SIM_STOP;
    for (unsigned i = 0; i < PA10_AXES; i++) {
        pa10_sim_joint_t *j = &s->j[i];
        if (!used(s, i))
            continue;
        j->brake_cmd = true;
        if (drop_now) {
            j->servo_on = false;
            j->drop_servo = false;
        } else if (j->servo_on) {
            j->drop_servo = true;
        }
    }
}

static void axis_alarm(pa10_sim_t *s, unsigned i, uint8_t code)
{
    s->j[i].alarm = code;
    enter_stop(s, true);
}

static void cpu_alarm(pa10_sim_t *s, uint8_t code)
{
    s->cpu_alarm = code;
    enter_stop(s, true);
}

static void watchdog_trip(pa10_sim_t *s)
{
    s->watchdog_trips++;
    for (unsigned i = 0; i < PA10_AXES; i++)
        if (used(s, i))
            s->j[i].alarm = PA10_ALARM_COMM_TIMEOUT;
    s->cpu_alarm = PA10_CPU_ALARM_HOST_TIMEOUT;
    enter_stop(s, false);
}

/* Clear the comm-CPU alarm if its cause is gone: a switch still in its
 * alarm state keeps (or re-latches) its own alarm, in table order. A
 * communication time-out always clears. */
static void clear_cpu_alarm(pa10_sim_t *s)
{
    s->cpu_alarm = 0;
    for (unsigned k = 0; k < SIM_SWITCHES; k++) {
        if (switch_cause(s, k)) {
            s->cpu_alarm = switch_map[k].alarm;
            return;
        }
    }
}

/* ---- init and inputs ------------------------------------------------ */

PA10_API int pa10_sim_init(pa10_sim_t *s, const pa10_sim_params_t *p,
                           const pa10_sim_start_t *start)
{
    if (!s)
        return PA10_EINVAL;
    pa10_sim_params_t def;
    if (!p) {
        int rc = pa10_sim_params_default(&def, PA10_VARIANT_7C);
        if (rc != 0)
            return rc;
        p = &def;
    }
    if (!params_valid(p))
        return PA10_EINVAL;
    pa10_sim_start_t zero;
    if (!start) {
        memset(&zero, 0, sizeof zero);
        start = &zero;
    }
    bool any_alarm = false;
    for (unsigned i = 0; i < PA10_AXES; i++) {
        double a = start->angle[i];
        if (!isfinite(a) || fabs(a) > p->joints.joint[i].mech_limit)
            return PA10_ERANGE;
        if (start->alarm[i] != 0) {
            if (!p->joints.joint[i].used)
                return PA10_EINVAL;
            any_alarm = true;
        }
    }

    memset(s, 0, sizeof *s);
    s->p = *p;
    /* Raised alarms win over brakes_released: stop mode, brakes on. */
    bool released = start->brakes_released && !any_alarm;
    s->mode = released ? PA10_SIM_BRAKE_RELEASE : PA10_SIM_STOP;
    for (unsigned i = 0; i < PA10_AXES; i++) {
        pa10_sim_joint_t *j = &s->j[i];
        j->angle = start->angle[i];
        bool free_brake = released && used(s, i);
        j->brake_cmd = !free_brake;
        j->brake_engaged = !free_brake;
        j->alarm = start->alarm[i];
        s->reply_angle[i] = NAN; /* no sine cached yet */
    }
    return 0;
}

PA10_API int pa10_sim_set_switch(pa10_sim_t *s, pa10_sim_switch_t sw, bool on)
{
    if (!s || (unsigned)sw >= SIM_SWITCHES)
        return PA10_EINVAL;
    unsigned k = (unsigned)sw;
    s->sw[k] = on;
    const sim_switch_map_t *m = &switch_map[k];
    if (m->alarm != 0 && on == m->alarm_when) {
        /* The dead-man alarm needs monitoring and control mode; the
         * emergency stop and the limit switch brake in every mode. */
        if (!m->monitored || (s->mode == PA10_SIM_CONTROL && deadman_monitored(s)))
            cpu_alarm(s, m->alarm);
    }
    return 0;
}

PA10_API int pa10_sim_pin(pa10_sim_t *s, unsigned axis, bool pinned)
{
    if (!s || axis >= PA10_AXES)
        return PA10_EINVAL;
    s->j[axis].pinned = pinned;
    if (pinned)
        s->j[axis].speed = 0.0;
    return 0;
}

PA10_API int pa10_sim_cut_link(pa10_sim_t *s, bool cut)
{
    if (!s)
        return PA10_EINVAL;
    s->link_cut = cut;
    return 0;
}

PA10_API int pa10_sim_set_lag(pa10_sim_t *s, unsigned axis, double lag)
{
    if (!s || axis >= PA10_AXES)
        return PA10_EINVAL;
    if (!nonneg_finite(lag))
        return PA10_ERANGE;
    s->p.lag[axis] = lag;
    s->step_h = 0.0; /* the lag factors are computed again at the next step */
    return 0;
}

PA10_API int pa10_sim_raise_alarm(pa10_sim_t *s, unsigned axis, uint8_t code)
{
    if (!s || axis >= PA10_AXES || code == 0 || !used(s, axis))
        return PA10_EINVAL;
    axis_alarm(s, axis, code);
    return 0;
}

/* ---- dynamics ------------------------------------------------------- */

static double toward(double x, double target, double max_delta)
{
    if (target > x + max_delta)
        return x + max_delta;
    if (target < x - max_delta)
        return x - max_delta;
    return target;
}

/* The speed lag over one sub-step: from v toward the ramp r, alpha = 1 -
 * exp(-h / lag) (step_factors): exact for a first-order lag. */
static inline double follow(double v, double r, double alpha)
{
    return v + (r - v) * alpha;
}

/* The speed servo of axis i at `angle` and speed v: the new speed; the
 * target and the ramp updated. */
static inline double servo_speed(pa10_sim_t *s, unsigned i, double angle, double v)
{
    pa10_sim_joint_t *j = &s->j[i];
    const double lim = s->p.joints.joint[i].servo_limit;
    const double lag = s->p.lag[i], alpha = s->step_alpha[i], dr = s->step_ramp[i];
    /* Target, cut to zero outward while at/over the servo limit. */
    double target = j->target; /* act_speed in rad/s (apply_c) */
    if (fabs(angle) >= lim) { /* rare: one test in range */
        if (angle >= lim && target > 0.0)
            target = 0.0;
        if (angle <= -lim && target < 0.0)
            target = 0.0;
    }
    const double ramp = toward(j->ramp, target, dr); /* accel * h */
    j->ramp = ramp;
    if (lag <= 0.0)
        return ramp;
    return follow(v, ramp, alpha);
}

/* The speed of used axis i after a sub-step of h, from what drives it
 * (speed servo, brake, torque servo, or nothing); updates its ramp and
 * target in the speed servo. Reads the state into locals first: stores
 * through `j` would otherwise force every parameter to be loaded again. */
static double step_speed(pa10_sim_t *s, unsigned i, double h, bool speed_servo)
{
    const pa10_sim_params_t *p = &s->p;
    const pa10_joint_t *jt = &p->joints.joint[i];
    pa10_sim_joint_t *j = &s->j[i];
    const double angle = j->angle;
    double v = j->speed;

    if (speed_servo) {
        v = servo_speed(s, i, angle, v);
    } else if (j->brake_engaged) {
        /* Braked: decelerate to zero, then hold; gravity does nothing. */
        v = toward(v, 0.0, p->brake_decel[i] * h);
    } else if (j->servo_on) {
        /* Torque mode. */
        double tau = units_counts_to_torque(j->act_torque, jt->rated_torque) * p->gear_ratio;
        v += (tau + gravity_torque(s, i, angle)) / p->inertia[i] * h;
    } else {
        /* Free joint: gravity sag and viscous friction. */
        const double g = p->gravity_accel[i] == 0.0 ? 0.0 : p->gravity_accel[i] * sin(angle);
        v += (g - p->friction * v) * h;
    }
    if (j->pinned)
        v = 0.0; /* blocked: cannot move, whatever drives it */
    if (!speed_servo)
        j->ramp = v; /* bumpless hand-over when the speed servo takes over */
    return v;
}

/* The brake of axis j over a sub-step of h: the actual state follows the
 * command after its delay; a watchdog trip drops the servo once it holds. */
static void step_brake(const pa10_sim_params_t *p, pa10_sim_joint_t *j, double h)
{
    if (j->brake_cmd != j->brake_engaged) {
        j->brake_timer += h;
        double delay = j->brake_cmd ? p->brake_engage_delay : p->brake_release_delay;
        if (j->brake_timer + SIM_TEPS >= delay) {
            j->brake_engaged = j->brake_cmd;
            j->brake_timer = 0.0;
        }
    } else {
        j->brake_timer = 0.0;
    }
    if (j->drop_servo && j->brake_engaged) {
        j->servo_on = false;
        j->drop_servo = false;
    }
}

/* The brake commanded free and free, the servo on, not pinned, speed
 * mode: the four flags compared at once (they are adjacent bytes). */
_Static_assert(offsetof(pa10_sim_joint_t, brake_engaged) ==
                       offsetof(pa10_sim_joint_t, brake_cmd) + 1 &&
                   offsetof(pa10_sim_joint_t, servo_on) ==
                       offsetof(pa10_sim_joint_t, brake_cmd) + 2 &&
                   offsetof(pa10_sim_joint_t, pinned) == offsetof(pa10_sim_joint_t, brake_cmd) + 3,
               "the joint's four flags are adjacent");

static inline bool in_speed_servo(const pa10_sim_joint_t *j)
{
    static const bool want[4] = {false, false, true, false}; /* cmd, engaged, servo, pinned */
    uint32_t have, w;
    memcpy(&have, (const unsigned char *)j + offsetof(pa10_sim_joint_t, brake_cmd), 4);
    memcpy(&w, want, 4);
    return have == w && !(j->act_word & PA10_CW_TORQUE);
}

/* One sub-step of h seconds for used axis i. Returns an alarm code to
 * raise (0 for none). */
static uint8_t step_joint(pa10_sim_t *s, unsigned i, double h)
{
    const pa10_sim_params_t *p = &s->p;
    const pa10_joint_t *jt = &p->joints.joint[i];
    pa10_sim_joint_t *j = &s->j[i];
    uint8_t raise = 0;

    const double lim = jt->servo_limit, mech = jt->mech_limit, overvel = s->step_overvel[i];
    const double angle = j->angle;
    bool servo_on, speed_servo;
    double v;
    if (in_speed_servo(j)) {
        /* the usual case: what step_brake and step_speed would do */
        j->brake_timer = 0.0;
        servo_on = speed_servo = true;
        v = servo_speed(s, i, angle, j->speed);
    } else {
        step_brake(p, j, h);
        servo_on = j->servo_on;
        speed_servo = servo_on && !j->brake_engaged && !(j->act_word & PA10_CW_TORQUE);
        v = step_speed(s, i, h, speed_servo);
    }

    double a = angle + v * h;
    if (servo_on && fabs(a) > lim) {
        /* Servo limit: no outward motion past it, motion away allowed. */
        if (v > 0.0 && a > lim) {
            a = angle > lim ? angle : lim;
            v = 0.0;
            if (j->ramp > 0.0)
                j->ramp = 0.0;
        } else if (v < 0.0 && a < -lim) {
            a = angle < -lim ? angle : -lim;
            v = 0.0;
            if (j->ramp < 0.0)
                j->ramp = 0.0;
        }
    }
    if (fabs(a) > mech) {
        /* Mechanical hard stop. */
        a = a > 0.0 ? mech : -mech;
        v = 0.0;
        j->ramp = 0.0;
        raise = PA10_ALARM_POSITION_LIMIT;
    }
    j->angle = a;
    j->speed = v;

    /* Over-velocity (servo on). */
    if (servo_on && fabs(v) > overvel) { /* overvel_ratio * max_speed */
        j->overvel_timer += h;
        if (j->overvel_timer > p->overvel_time + SIM_TEPS)
            raise = PA10_ALARM_OVER_VELOCITY;
    } else {
        j->overvel_timer = 0.0;
    }
    /* Velocity deviation (speed servo active). */
    if (speed_servo && fabs(j->ramp - v) > p->veldev_threshold) {
        j->veldev_timer += h;
        if (j->veldev_timer > p->veldev_time + SIM_TEPS)
            raise = PA10_ALARM_VELOCITY_DEVIATION;
    } else {
        j->veldev_timer = 0.0;
    }
    return raise;
}

/* The speed lag's factor per axis for sub-steps of h: computed once for a
 * run of equal steps instead of one exp() per axis and step. */
static void step_factors(pa10_sim_t *s, double h)
{
    for (unsigned i = 0; i < PA10_AXES; i++) {
        s->step_alpha[i] = s->p.lag[i] > 0.0 ? 1.0 - exp(-h / s->p.lag[i]) : 1.0;
        s->step_ramp[i] = s->p.accel[i] * h;
        s->step_overvel[i] = s->p.overvel_ratio * s->p.joints.joint[i].max_speed;
        /* advance_steady's bound: the nearer of the servo limit (target cut,
         * clamp) and the hard stop, less its margin; -1 (never) without a lag */
        const pa10_joint_t *jt = &s->p.joints.joint[i];
        const double lim = jt->servo_limit < jt->mech_limit ? jt->servo_limit : jt->mech_limit;
        s->step_lim[i] = s->p.lag[i] > 0.0 ? lim / STEADY_MARGIN : -1.0;
    }
    s->step_h = h;
}

static void substep(pa10_sim_t *s, double h)
{
    s->time += h;
    if (s->mode == PA10_SIM_CONTROL) {
        s->since_command += h;
        if (s->since_command > s->p.watchdog + SIM_TEPS)
            watchdog_trip(s);
    }
    for (unsigned i = 0; i < PA10_AXES; i++) {
        if (!used(s, i))
            continue;
        uint8_t code = step_joint(s, i, h);
        if (code != 0)
            axis_alarm(s, i, code);
    }
}

/*
 * The usual advance, joint by joint. The joints of one sub-step interact
 * only through an alarm (which stops them all) and the watchdog; when
 * neither can happen in these n sub-steps and every used joint is in the
 * plain speed servo, far from its limits, each joint's n sub-steps can run
 * in a row, in registers. They are the very operations of step_joint's
 * speed-servo case (servo_speed, then the angle) in the same order, so the
 * results are bitwise those of substep().
 *
 * "Far" is proved before anything runs, from bounds: the ramp moves from
 * its value toward the target and stays between them, the speed follows
 * the ramp through the lag (a convex combination, 0 < alpha <= 1) and
 * stays between its own value and the ramp's, so every speed and ramp of
 * the n sub-steps lies in [lo, hi], the hull of speed, ramp and target
 * now, and the angle moves by at most n * h * max(|lo|, |hi|). With a
 * relative margin for rounding, no sub-step can then reach the servo limit
 * or the hard stop (nor cut the target there), exceed the over-velocity
 * speed, or see a velocity deviation over its threshold: the alarm timers
 * stay 0. When any joint is not that far, false, with nothing changed: the
 * caller runs the interleaved sub-steps.
 */
static bool advance_steady(pa10_sim_t *s, uint64_t n, double h)
{
    /* the clock and the watchdog first, as substep() adds them up */
    double t = s->time, since = s->since_command;
    const bool control = s->mode == PA10_SIM_CONTROL;
    for (uint64_t k = 0; k < n; k++) {
        t += h;
        if (control) {
            since += h;
            if (since > s->p.watchdog + SIM_TEPS)
                return false;
        }
    }
    const double thr = s->p.veldev_threshold, span = (double)n * h;
    /* joint by joint: proved, then run and stored; a joint that fails the
     * proof puts back the ones before it (each proof reads its own joint
     * only, so proving all first would do too, but costs 13 instructions a
     * cycle more by callgrind) */
    double saved[PA10_AXES][4];
    for (unsigned i = 0; i < PA10_AXES; i++) {
        pa10_sim_joint_t *j = &s->j[i];
        if (!used(s, i))
            continue;
        const double target = j->target, v0 = j->speed, r0 = j->ramp, a0 = j->angle;
        double lo = v0 < r0 ? v0 : r0, hi = v0 < r0 ? r0 : v0;
        lo = target < lo ? target : lo;
        hi = target > hi ? target : hi;
        const double vmax = (-lo > hi ? -lo : hi) * STEADY_MARGIN;
        /* the timers are sums of sub-steps, never negative: both 0 when their sum is */
        if (!in_speed_servo(j) || j->overvel_timer + j->veldev_timer != 0.0 ||
            !(fabs(a0) + span * vmax < s->step_lim[i] && vmax <= s->step_overvel[i] &&
              (hi - lo) * STEADY_MARGIN <= thr)) {
            for (unsigned k = 0; k < i; k++) {
                if (!used(s, k))
                    continue;
                s->j[k].angle = saved[k][0];
                s->j[k].speed = saved[k][1];
                s->j[k].ramp = saved[k][2];
                s->j[k].brake_timer = saved[k][3];
            }
            return false;
        }
        saved[i][0] = a0;
        saved[i][1] = v0;
        saved[i][2] = r0;
        saved[i][3] = j->brake_timer;
        const double alpha = s->step_alpha[i], dr = s->step_ramp[i];
        double a = a0, v = v0, r = r0;
        for (uint64_t k = 0; k < n; k++) {
            r = toward(r, target, dr);
            v = follow(v, r, alpha);
            a = a + v * h;
        }
        j->angle = a;
        j->speed = v;
        j->ramp = r;
        j->brake_timer = 0.0; /* the alarm timers stay 0: nothing ran them */
    }
    s->time = t;
    s->since_command = since;
    return true;
}

/* pa10_sim_advance and pa10_sim_advance_way (sim_internal.h); inlined into
 * both, so that pa10_sim_advance pays nothing for the choice. */
SIM_ALWAYS_INLINE static inline int advance(pa10_sim_t *s, double dt, bool steady, bool *took_steady)
{
    if (took_steady)
        *took_steady = false;
    if (!s || !nonneg_finite(dt))
        return PA10_EINVAL;
    if (dt == 0.0)
        return 0;
    double nd;
    if (dt == s->step_dt) {
        nd = s->step_nd; /* the same period as last time: the same split */
    } else {
        nd = ceil(dt / s->p.step - SIM_TEPS);
        if (nd < 1.0)
            nd = 1.0;
        if (nd > SIM_MAX_STEPS)
            return PA10_EINVAL;
        s->step_dt = dt;
        s->step_nd = nd;
    }
    uint64_t n = (uint64_t)nd;
    double h = dt / nd;
    if (h != s->step_h)
        step_factors(s, h);
    if (steady && advance_steady(s, n, h)) {
        if (took_steady)
            *took_steady = true;
        return 0;
    }
    for (uint64_t k = 0; k < n; k++)
        substep(s, h);
    return 0;
}

PA10_API int pa10_sim_advance(pa10_sim_t *s, double dt)
{
    return advance(s, dt, true, NULL);
}

int pa10_sim_advance_way(pa10_sim_t *s, double dt, bool steady, bool *took_steady)
{
    return advance(s, dt, steady, took_steady);
}

/* ---- commands ------------------------------------------------------- */

static void apply_c(pa10_sim_t *s, const pa10_cmd_c_t *c)
{
    const bool control = s->mode == PA10_SIM_CONTROL; /* unchanged in the loop */
    s->trailer = c->trailer;
    for (unsigned i = 0; i < PA10_AXES; i++) {
        pa10_sim_joint_t *j = &s->j[i];
        if (!used(s, i))
            continue; /* unused slot: frozen, command ignored */
        /* in locals: the stores below could alias the command (same types) */
        const uint16_t word = c->axis[i].word;
        const int16_t speed = c->axis[i].speed, torque = c->axis[i].torque;
        j->cmd_word = word;
        j->cmd_speed = speed;
        j->cmd_torque = torque;
        if (!control)
            continue; /* recorded, changes nothing */
        j->act_word = word;
        j->act_speed = speed;
        j->target = units_counts_to_speed(speed); /* once per command, not per sub-step */
        j->act_torque = torque;
        j->servo_on = (word & PA10_CW_SERVO) != 0;
        j->drop_servo = false;
        j->brake_cmd = (word & PA10_CW_BRAKE) != 0;
    }
    if (!control)
        return;
    s->since_command = 0.0;
    if (switch_cause(s, PA10_SW_DEADMAN))
        cpu_alarm(s, switch_map[PA10_SW_DEADMAN].alarm);
}

static void apply_a(pa10_sim_t *s, uint16_t number)
{
    if (number < s->p.axis_base)
        return;
    unsigned i = (unsigned)number - s->p.axis_base;
    if (i >= PA10_AXES)
        return;
    if (used(s, i) && !axis_alarm_cause(s, i))
        s->j[i].alarm = 0;
    clear_cpu_alarm(s);
}

/* The torque counts reported for used axis i: motor_torque's, with the
 * sine of an angle that has not changed since the last reply (a joint at
 * rest) not computed again (written out: through motor_torque_at it costs
 * 26 instructions a cycle more by callgrind). */
static int16_t reply_torque(pa10_sim_t *s, unsigned i)
{
    const pa10_sim_joint_t *j = &s->j[i];
    const double rated = s->p.joints.joint[i].rated_torque;
    double tq;
    if (!j->servo_on)
        return 0;
    if (j->act_word & PA10_CW_TORQUE) {
        tq = units_counts_to_torque(j->act_torque, rated);
    } else {
        const double g = s->p.gravity_torque[i];
        if (g == 0.0)
            return 0;
        if (!(j->angle == s->reply_angle[i])) { /* NaN at start: never equal */
            s->reply_angle[i] = j->angle;
            s->reply_sin[i] = sin(j->angle);
        }
        tq = -(g * s->reply_sin[i]) / s->p.gear_ratio;
    }
    return tq == 0.0 ? 0 : units_torque_to_counts(tq, rated);
}

static int reply_c(pa10_sim_t *s, uint8_t seq, uint8_t *reply, size_t cap)
{
    size_t need = s->p.extended_reply ? PA10_LEN_C_REPLY_EXT : PA10_LEN_C_REPLY;
    if (cap < need)
        return PA10_ENOSPC;
    /* Every field the codec reads is set below (no memset of the whole). */
    pa10_reply_c_t r;
    r.seq = seq;
    bool servo_on = false; /* any used axis's servo on, for cpu_status_with */
    for (unsigned i = 0; i < PA10_AXES; i++) {
        if (!used(s, i)) {
            r.axis[i] = (pa10_axis_reply_t){0}; /* zero in every field */
            continue;
        }
        const pa10_sim_joint_t *j = &s->j[i];
        servo_on |= j->servo_on;
        r.axis[i].status = used_axis_status(s, i);
        r.axis[i].angle = units_angle_to_counts(j->angle);
        r.axis[i].speed = units_speed_to_counts(j->speed);
        r.axis[i].torque = reply_torque(s, i);
    }
    r.cpu_status = cpu_status_with(s, servo_on);
    r.has_inputs = s->p.extended_reply;
    r.din = 0; /* the model has no inputs */
    memset(r.ain, 0, sizeof r.ain);
    return pa10_encode_c_reply(reply, cap, &r);
}

PA10_API int pa10_sim_handle(pa10_sim_t *s, const uint8_t *cmd, size_t len, uint8_t *reply,
                             size_t cap)
{
    if (!s || !cmd || (!reply && cap != 0))
        return PA10_EINVAL;
    if (s->link_cut) {
        s->lost++;
        return 0;
    }
    pa10_cmd_t c;
    int rc = pa10_decode_cmd(cmd, len, &c);
    if (rc < 0) {
        s->rejected++;
        return rc;
    }
    s->commands++;
    s->last_seq = c.seq;

    switch (c.cmd) {
    case PA10_CMD_START:
        if (s->mode == PA10_SIM_STOP && !alarm_latched(s)) {
            s->mode = PA10_SIM_CONTROL;
            s->since_command = 0.0;
        }
        break;
    case PA10_CMD_END:
        if (s->mode != PA10_SIM_STOP)
            enter_stop(s, true);
        break;
    case PA10_CMD_BRAKE_FREE:
        /* Refused while the emergency stop or the limit switch holds the
         * brakes. */
        if (s->mode == PA10_SIM_STOP && !s->sw[PA10_SW_ESTOP] && !s->sw[PA10_SW_LIMIT]) {
            s->mode = PA10_SIM_BRAKE_RELEASE;
            for (unsigned i = 0; i < PA10_AXES; i++) {
                if (!used(s, i))
                    continue;
                s->j[i].servo_on = false;
                s->j[i].drop_servo = false;
                s->j[i].brake_cmd = false;
            }
        }
        break;
    case PA10_CMD_ALARM_CLEAR:
        apply_a(s, c.axis);
        break;
    case PA10_CMD_CONTROL:
        apply_c(s, &c.c);
        return reply_c(s, c.seq, reply, cap);
    default:
        break; /* the codec accepts nothing else */
    }
    if (cap < PA10_LEN_SHORT)
        return PA10_ENOSPC;
    reply[0] = c.seq;
    reply[1] = (uint8_t)c.cmd;
    return PA10_LEN_SHORT;
}

/* ---- state ---------------------------------------------------------- */

PA10_API int pa10_sim_get_state(const pa10_sim_t *s, pa10_sim_state_t *st)
{
    if (!s || !st)
        return PA10_EINVAL;
    memset(st, 0, sizeof *st);
    st->mode = s->mode;
    st->time = s->time;
    for (unsigned i = 0; i < PA10_AXES; i++) {
        const pa10_sim_joint_t *j = &s->j[i];
        pa10_sim_axis_t *a = &st->axis[i];
        a->cmd_word = j->cmd_word;
        a->cmd_speed = j->cmd_speed;
        a->cmd_torque = j->cmd_torque;
        a->brake_engaged = j->brake_engaged;
        a->servo_on = j->servo_on;
        a->pinned = j->pinned;
        a->angle = j->angle;
        a->speed = j->speed;
        a->torque = motor_torque(s, i);
        a->alarm = j->alarm;
        a->status = axis_status(s, i);
    }
    st->cpu_status = cpu_status(s);
    st->cpu_alarm = s->cpu_alarm;
    st->trailer = s->trailer;
    st->since_command = s->since_command;
    st->watchdog_trips = s->watchdog_trips;
    st->last_seq = s->last_seq;
    st->commands = s->commands;
    st->rejected = s->rejected;
    for (unsigned k = 0; k < SIM_SWITCHES; k++)
        st->switches[k] = s->sw[k];
    st->link_cut = s->link_cut;
    st->lost = s->lost;
    return 0;
}

PA10_API const char *pa10_sim_mode_name(pa10_sim_mode_t mode)
{
    switch (mode) {
    case PA10_SIM_STOP:
        return "stop";
    case PA10_SIM_CONTROL:
        return "control";
    case PA10_SIM_BRAKE_RELEASE:
        return "brake-release";
    }
    return "?";
}

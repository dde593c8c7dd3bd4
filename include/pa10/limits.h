/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 limit checker: turns a requested joint-velocity setpoint into the
 * command actually sent, one cycle at a time. docs/limits.md gives every
 * stage with its formula.
 *
 * Stages, in this order, per axis:
 *   1. non-finite rejection: any NaN/Inf in the setpoint rejects the whole
 *      vector (PA10_ENONFINITE); the setpoint is then taken as zero on every
 *      axis, so the arm decelerates;
 *   2. speed clamp to ±max_speed;
 *   3. acceleration limit: |cmd - prev| <= max_accel * period;
 *   4. a joint at or beyond a software limit may only move back toward its
 *      range, at most at return_fraction * max_speed; then the
 *      braking-distance shrink near each software limit (may decelerate
 *      harder than stage 3 allows, never accelerate);
 *   5. conversion to speed counts, never above floor(max_speed * 5000).
 * Unused slots (S3 on a PA10-6C) always get 0.
 *
 * Pure, deterministic, allocation-free, thread-safe on distinct data.
 */
#ifndef PA10_LIMITS_H
#define PA10_LIMITS_H

#include <stdint.h>

#include <pa10/export.h>
#include <pa10/joints.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Kinds of clamp and rejection, counted per axis. */
typedef enum pa10_clamp {
    PA10_CLAMP_NONFINITE = 0, /**< setpoint was NaN or infinite */
    PA10_CLAMP_SPEED,         /**< speed above the axis maximum */
    PA10_CLAMP_ACCEL,         /**< change above the acceleration limit */
    PA10_CLAMP_BRAKE,         /**< shrunk to stop before a software limit */
    PA10_CLAMP_RANGE,         /**< at/beyond a software limit: outward motion removed */
    PA10_CLAMP_COUNT,         /**< count rounded above the axis maximum, cut back */
    PA10_CLAMP_KINDS
} pa10_clamp_t;

/** Name of a clamp kind ("speed", "accel", ...) or "?". */
PA10_API const char *pa10_clamp_name(pa10_clamp_t kind);

/** Per-axis counters of every clamp and rejection, by kind. */
typedef struct pa10_limit_counters {
    uint32_t n[PA10_AXES][PA10_CLAMP_KINDS];
} pa10_limit_counters_t;

/**
 * What the braking-distance stage assumes about the cabinet. The defaults
 * (pa10_limit_params_default) are the simulator's worst plausible values,
 * so that the promise of docs/limits.md holds against them.
 */
typedef struct pa10_limit_params {
    double period;                 /**< s, host cycle period (default 0.001) */
    double lag;                    /**< s, servo speed-lag time constant allowed for */
    double watchdog;               /**< s, cabinet watchdog after the last command */
    double brake_delay;            /**< s, brake engage delay */
    double brake_decel[PA10_AXES]; /**< rad/s², weakest braked deceleration */
    double return_fraction;        /**< of max speed, for moving back into range (0.25) */
    double link_timeout;           /**< s of missing replies after which the host declares the
                                        link lost (default: `watchdog`, 0.006) */
} pa10_limit_params_t;

/** Fill `p` with the defaults for a period in seconds. Returns 0 or PA10_EINVAL. */
PA10_API int pa10_limit_params_default(pa10_limit_params_t *p, double period);

/**
 * Check parameters the way pa10_limit_check does: finite, period > 0,
 * times (link_timeout included) >= 0, brake decelerations > 0,
 * return_fraction in 0..1. Returns 0,
 * PA10_EINVAL (NULL) or PA10_ERANGE.
 */
PA10_API int pa10_limit_params_validate(const pa10_limit_params_t *p);

/**
 * The largest speed (rad/s, >= 0) toward a software limit that leaves the
 * axis able to stop before it: the smaller of
 *   host stop:  v*(4*lag + period) + v²/(2*max_accel)          <= d
 *   link lost:  v*(4*lag + period + watchdog + brake_delay)
 *               + v²/(2*brake_decel[axis])                       <= d + (servo - soft)
 * where d >= 0 is the distance left to the software limit. The servo's
 * first-order lag is allowed for as four time constants: the braking law's
 * final approach (v = d/T) is then critically damped against it and cannot
 * overshoot (docs/limits.md). Returns 0 for d <= 0, a non-finite d, NULL
 * or axis >= PA10_AXES. Pure; exposed for tests and documentation.
 */
PA10_API double pa10_limit_brake_speed(const pa10_joint_t *j, const pa10_limit_params_t *p,
                                       unsigned axis, double d);

/**
 * One cycle of the checker.
 *   t, p      table and parameters in force
 *   prev      [7] the command (rad/s) sent last cycle (as sent: counts/5000)
 *   angle     [7] measured joint angles (rad)
 *   setpoint  [7] requested velocities (rad/s)
 *   cmd       [7] out: the command in rad/s, exactly counts/5000
 *   counts    [7] out: the speed counts to send
 *   cnt       counters to increment (may be NULL)
 * The braking stage uses angle[i] less half an angle count (the measured
 * angle is known to that much).
 * Returns 0, PA10_ENONFINITE (the whole setpoint rejected and treated as
 * zero; cmd/counts are still valid and decelerate), or PA10_EINVAL for NULL
 * arguments, a non-finite measured angle or previous command, parameters
 * out of range (anything non-finite, period or a brake deceleration <= 0,
 * a negative time, return_fraction outside 0..1), or a table
 * pa10_joints_validate() refuses (then cmd/counts, if not NULL, are zero).
 */
PA10_API int pa10_limit_check(const pa10_joint_table_t *t, const pa10_limit_params_t *p,
                              const double prev[PA10_AXES], const double angle[PA10_AXES],
                              const double setpoint[PA10_AXES], double cmd[PA10_AXES],
                              int16_t counts[PA10_AXES], pa10_limit_counters_t *cnt);

/*
 * The cycle's path. pa10_limit_check validates its table and parameters on
 * every call; a host cycle validates them once (pa10_limit_prepare) and
 * then only checks, cheaply, that they are still the ones found valid.
 */

/**
 * A table and parameters found valid: their checksum (0: none yet) and
 * what the checker derives from them once instead of every cycle.
 */
typedef struct pa10_limit_guard {
    uint64_t stamp; /**< checksum of the table, parameters and `free` as validated, 0 = none */
    double free[PA10_AXES]; /**< rad, per axis: the distance to a software limit from which
                                 the braking stage leaves the speed alone */
} pa10_limit_guard_t;

/**
 * Validate `t` and `p` (as pa10_limit_check does), derive `g->free` from
 * them and stamp `g` with the checksum of all three. Returns 0, or
 * PA10_EINVAL (NULL, or a table or parameters refused; the stamp is then 0).
 */
PA10_API int pa10_limit_prepare(pa10_limit_guard_t *g, const pa10_joint_table_t *t,
                                const pa10_limit_params_t *p);

/**
 * One cycle of the checker for a host whose angle is known to lie in
 * lo[i]..hi[i] (equal bounds: measured; apart: predicted while replies
 * are missing, pa10_limit_predict). The software-limit stages use hi
 * toward the upper limit and lo toward the lower one, so the command is
 * safe for every angle in the bounds. The table and parameters are not
 * validated again unless their checksum differs from `g`'s stamp (changed
 * or corrupted): then they are, and `g` is stamped anew. Same results as
 * pa10_limit_check otherwise; PA10_EINVAL also for lo > hi or non-finite
 * bounds (cmd/counts are then zero). `cmd` may be NULL when only the
 * counts are wanted.
 */
PA10_API int pa10_limit_check_guarded(pa10_limit_guard_t *g, const pa10_joint_table_t *t,
                                      const pa10_limit_params_t *p,
                                      const double prev[PA10_AXES], const double lo[PA10_AXES],
                                      const double hi[PA10_AXES],
                                      const double setpoint[PA10_AXES], double cmd[PA10_AXES],
                                      int16_t counts[PA10_AXES], pa10_limit_counters_t *cnt);

/**
 * Move the angle bounds lo/hi over one cycle whose reply is missing: the
 * cabinet executed `prev` (rad/s, the command in force during that period)
 * and its servo follows from `speed` (rad/s, the speed measured last), so
 * each axis moved at a speed between the two: lo grows by the smaller times
 * the period, hi by the larger. Does nothing with a NULL argument.
 */
PA10_API void pa10_limit_predict(const pa10_limit_params_t *p, double lo[PA10_AXES],
                                 double hi[PA10_AXES], const double speed[PA10_AXES],
                                 const double prev[PA10_AXES]);

#ifdef __cplusplus
}
#endif

#endif

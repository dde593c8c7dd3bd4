/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 `sim:` transport: the simulated cabinet (<pa10/sim.h>) in-process.
 *
 * URI: sim:[?key=value&...]
 *   realtime=0|1     pace on the host's monotonic clock (default: the
 *                    handle's `realtime` option, false: virtual time, one
 *                    period per cycle, no sleeping)
 *   params=default|worst   the model's parameter set (pa10_sim_params_*)
 *   variant=7c|6c    arm variant of the model (default: the handle's table)
 *   watchdog=DUR     the model's watchdog (e.g. 6ms)
 *   lag=DUR          the model's speed lag on every axis
 *   angles=A,..,A    start angles in degrees, S1..W2 (7 numbers)
 *   extended=0|1     84-byte replies
 *   axis_base=0|1    the model's A-command numbering
 * Unknown keys and bad values are PA10_EURI / PA10_ERANGE with a detail.
 *
 * In virtual time the model advances exactly one period per host cycle
 * whether or not a frame was delivered, so dropped frames and watchdogs
 * behave as on a real link.
 */
#ifndef PA10_SIM_LINK_H
#define PA10_SIM_LINK_H

#include <stddef.h>

#include <pa10/export.h>
#include <pa10/pa10.h>
#include <pa10/sim.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Driver constructor (used by pa10_open for "sim:"): open the sim
 * transport into `storage` with the options in `rest` (the URI after
 * "sim:"). Returns 0 and sets *ops, or PA10_EURI/PA10_ERANGE/PA10_ENOSPC.
 */
PA10_API int pa10_sim_link_open(pa10_t *arm, void *storage, size_t size, const char *rest,
                                const pa10_transport_ops_t **ops);

/**
 * pa10_open_opts(arm, uri, opts), with the simulated cabinet of a `sim:`
 * in `uri` (also inside a wrapper: `fault:sim:`) built from `params`
 * instead of the default set of the handle's variant (NULL: the default
 * set). The URI's own options still win: params=, variant= (its joint
 * table), watchdog=, lag=, extended=, axis_base=. A URI without `sim:`
 * ignores `params`. The simulator's parameters live here, not in
 * pa10_options_t, so a handle carries them only when it runs a
 * simulator. Returns what pa10_open_opts returns; not thread-safe with
 * other calls on the same handle (other threads may open their own).
 */
PA10_API int pa10_sim_link_open_params(pa10_t *arm, const char *uri, const pa10_options_t *opts,
                                       const pa10_sim_params_t *params);

/**
 * The model behind an arm opened on `sim:` (also through wrappers such as
 * `fault:sim:`), to set its start state and inputs and read its true state
 * with the <pa10/sim.h> calls; NULL if the arm's transport has none. The
 * pointer stays valid until pa10_close. Not thread-safe with pa10_cycle.
 */
PA10_API pa10_sim_t *pa10_sim_link_model(pa10_t *arm);

/** The simulator's scheme, also the configuration section of its parameters ([sim]). */
#define PA10_SIM_SCHEME "sim"

/** The `sim:` driver's descriptor (scheme, constructor, options; <pa10/transport.h>). */
PA10_API extern const pa10_driver_t pa10_sim_driver;

#ifdef __cplusplus
}
#endif

#endif

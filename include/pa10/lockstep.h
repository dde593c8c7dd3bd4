/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 `lockstep:` wrapper: simulated time on the host over a real link.
 *
 * URI: lockstep:INNER-URI#grace=DURATION   (the options follow the last '#')
 *   grace=DUR   how long, in wall-clock time, to wait for the reply to the
 *               command just sent before it counts as missing (default 2s,
 *               range 1ms..60s)
 *
 * For deterministic tests against a device whose own time is driven by the
 * commands it receives (`pa10-sim --lockstep`). The wrapper gives the host a
 * simulated clock: `now` starts at 0 and advances only through
 * `sleep_until` (the core's pacing), never by the wall clock; its props say
 * `virtual_time`. Each reply deadline the core passes to recv is simulated
 * too: recv waits, for real, up to `grace` after the send for the reply that
 * carries the sequence number of the command just sent, handing on every
 * other reply it reads meanwhile (old, duplicated or reordered ones, which
 * the core counts late or out of sequence). If that reply does not come
 * within the grace, recv answers PA10_ETIMEDOUT and the simulated clock
 * moves to the deadline: the reply is missing. Once it has been handed on,
 * recv answers PA10_ETIMEDOUT at once until the next send. So what is late
 * or lost is decided by the device (its fault injector) alone, never by how
 * loaded the machine is; the grace only has to exceed the worst scheduling
 * delay of the machine, and a missing reply costs one grace of wall time.
 *
 * The inner transport must run on the host's clock (a real link such as
 * udp: or serial:); an inner transport with simulated time of its own is
 * refused (PA10_EURI).
 */
#ifndef PA10_LOCKSTEP_H
#define PA10_LOCKSTEP_H

#include <stddef.h>

#include <pa10/export.h>
#include <pa10/pa10.h>
#include <pa10/transport.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The default grace, in seconds of wall-clock time. */
#define PA10_LOCKSTEP_GRACE_DEFAULT 2.0

/** The `lockstep:` driver's descriptor (scheme, constructor, options; <pa10/transport.h>). */
PA10_API extern const pa10_driver_t pa10_lockstep_driver;

/** Driver constructor (used by pa10_open for "lockstep:"). */
PA10_API int pa10_lockstep_open(pa10_t *arm, void *storage, size_t size, const char *rest,
                                const pa10_transport_ops_t **ops);

/**
 * Wrap a transport the caller opened itself (its ops table and state), as
 * pa10_fault_wrap does: `opts` is what follows '#' in a lockstep: URI
 * ("grace=500ms"; NULL or "" for none). The wrapper's state goes into
 * `storage` (PA10_ENOSPC when too small; 128 bytes suffice); the inner
 * state must outlive the wrapper, whose close closes it. Returns 0 and sets
 * *ops; PA10_EINVAL (NULL, or an inner table without send/recv/close),
 * PA10_EURI/PA10_ERANGE (options, with a detail in `arm`). Does not block.
 */
PA10_API int pa10_lockstep_wrap(pa10_t *arm, void *storage, size_t size, const char *opts,
                                const pa10_transport_ops_t *inner, void *inner_st,
                                const pa10_transport_ops_t **ops);

#ifdef __cplusplus
}
#endif

#endif

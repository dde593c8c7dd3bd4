/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 `fault:` wrapper: injects faults into any other transport.
 *
 * URI: fault:INNER-URI#key=value&...   (the options follow the last '#')
 *   drop=P      drop a reply with probability P (0..1)
 *   txdrop=P    drop a command before it reaches the cabinet
 *   delay=DUR   hold a reply back by DUR (e.g. 2ms) ...
 *   delayp=P    ... with probability P (default 1 when delay is given)
 *   dup=P       deliver a reply twice
 *   reorder=P   hold a reply back and deliver it after the next one
 *   corrupt=P   flip one bit in a reply's data (bytes 2..; invisible to the
 *               codec unless the transport has a CRC below the wrapper)
 *   truncate=P  drop a reply's last byte (visible: wrong length)
 *   badcmd=P    replace a reply's command character (visible)
 *   seq=P       replace a reply's sequence number (by seq + 64 mod 128)
 *   cut=N       after N commands the link is cut: nothing passes either way
 *   seed=N      random seed (default 1): the same seed, the same faults
 * Every decision is drawn in order from one seeded generator, so a run is
 * reproducible; delays run on the inner transport's clock (simulated time
 * on `sim:`). pa10_fault_get_stats() reports what was injected.
 */
#ifndef PA10_FAULT_H
#define PA10_FAULT_H

#include <stddef.h>
#include <stdint.h>

#include <pa10/export.h>
#include <pa10/pa10.h>

#ifdef __cplusplus
extern "C" {
#endif

/** What the wrapper injected. */
typedef struct pa10_fault_stats {
    uint64_t commands;   /**< commands passed to send */
    uint64_t replies;    /**< replies received from the inner transport */
    uint64_t dropped;    /**< replies dropped */
    uint64_t tx_dropped; /**< commands dropped */
    uint64_t delayed;    /**< replies delayed */
    uint64_t duplicated; /**< replies delivered twice */
    uint64_t reordered;  /**< replies held back behind the next one */
    uint64_t corrupted;  /**< replies with a flipped data bit */
    uint64_t truncated;  /**< replies cut short by one byte */
    uint64_t bad_cmd;    /**< replies with a replaced command character */
    uint64_t seq_replaced; /**< replies with a replaced sequence number */
    uint64_t cut_after;  /**< commands before the cut (0 = no cut configured) */
    int cut;             /**< 1 once the link has been cut */
} pa10_fault_stats_t;

/** Driver constructor (used by pa10_open for "fault:"). */
PA10_API int pa10_fault_open(pa10_t *arm, void *storage, size_t size, const char *rest,
                             const pa10_transport_ops_t **ops);

/**
 * Wrap a transport the caller opened itself (its ops table and state)
 * instead of one named by URI: the same injector for a link that has no URI,
 * such as the device side of pa10-sim, which wraps its own in-process link to
 * the model so that faults hit its replies. `opts` is what follows '#' in a
 * fault: URI ("drop=0.1&seed=3"; NULL or "" for none). The wrapper's state
 * goes into `storage` (PA10_ENOSPC when too small; a few KB suffice); the
 * inner state stays where the caller put it and must outlive the wrapper,
 * whose close closes it. Delays run on the inner transport's clock (the host
 * monotonic clock if it has none). Returns 0 and sets *ops; PA10_EINVAL
 * (NULL, or an inner table without send/recv/close), PA10_EURI/PA10_ERANGE
 * (options, with a detail in `arm`). Does not block.
 */
PA10_API int pa10_fault_wrap(pa10_t *arm, void *storage, size_t size, const char *opts,
                             const pa10_transport_ops_t *inner, void *inner_st,
                             const pa10_transport_ops_t **ops);

/**
 * What the first fault wrapper in the arm's transport injected so far.
 * Returns 0, PA10_EINVAL, or PA10_ENOTSUP when there is no fault wrapper.
 */
PA10_API int pa10_fault_get_stats(pa10_t *arm, pa10_fault_stats_t *st);

/** The `fault:` driver's descriptor (scheme, constructor, options; <pa10/transport.h>). */
PA10_API extern const pa10_driver_t pa10_fault_driver;

#ifdef __cplusplus
}
#endif

#endif

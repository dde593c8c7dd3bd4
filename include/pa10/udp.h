/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 `udp:` transport: one PA10 payload per UDP datagram, for
 * pa10-sim and for network bridges to the cabinet (docs/transports.md).
 *
 * URI: udp://HOST:PORT[?key=value&...]
 *   HOST    an IPv4 literal (127.0.0.1), an IPv6 literal in brackets
 *           ([::1]) or a host name (resolved with getaddrinfo; the first
 *           address that connects is used)
 *   PORT    1..65535
 *   timeout=DUR    the longest a reply is waited for after its command was
 *                  sent (e.g. 5ms); never beyond the core's reply deadline
 *                  (80 % of the period by default). Default: 0 = the core's
 *                  deadline alone.
 *   max_rate=HZ    the cycle rate the link is known to sustain (props
 *                  max_rate; pa10_open refuses a faster rate unless forced).
 *                  Default 0 = unknown, no limit.
 * Unknown keys and malformed values: PA10_EURI (PA10_ERANGE for a value out
 * of range), with a sentence in pa10_error_detail().
 *
 * The socket is connect()ed to the peer, so only its datagrams are received
 * and ICMP errors (port unreachable: ECONNREFUSED) surface as PA10_EIO with
 * the errno kept (pa10_last_os_error). It is non-blocking; a receive waits
 * with poll() until the absolute deadline on CLOCK_MONOTONIC. A datagram
 * longer than the caller's buffer, or an empty one, is PA10_EPROTO (counted
 * as malformed). A datagram the kernel refuses to queue (EAGAIN, ENOBUFS) is
 * treated as lost on the wire; every other send error is PA10_EIO.
 */
#ifndef PA10_UDP_H
#define PA10_UDP_H

#include <stddef.h>

#include <pa10/export.h>
#include <pa10/pa10.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Driver constructor (used by pa10_open for "udp:"): parse `rest` (the URI
 * after "udp:", i.e. "//HOST:PORT?..."), resolve, create and connect the
 * socket into `storage`. Returns 0 and sets *ops; PA10_EURI / PA10_ERANGE
 * (URI or option), PA10_ENOSPC (storage too small), PA10_EIO (socket or
 * connect failed; the errno is in the handle and the detail). Blocks only in
 * name resolution (not at all for literals). Not thread-safe with other
 * calls on the same handle.
 */
PA10_API int pa10_udp_open(pa10_t *arm, void *storage, size_t size, const char *rest,
                           const pa10_transport_ops_t **ops);

/** The `udp:` driver's descriptor (scheme, constructor, options; <pa10/transport.h>). */
PA10_API extern const pa10_driver_t pa10_udp_driver;

#ifdef __cplusplus
}
#endif

#endif

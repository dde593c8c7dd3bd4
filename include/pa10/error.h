/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 error model.
 *
 * Every call returns 0 (PA10_OK) on success or one negative pa10_err value.
 * pa10_strerror() turns any of them into a sentence. OS errors (errno) are
 * never returned directly: a driver returns PA10_EIO and keeps the errno in
 * the handle, see pa10_last_os_error() in <pa10/pa10.h>.
 */
#ifndef PA10_ERROR_H
#define PA10_ERROR_H

#include <pa10/export.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum pa10_err {
    PA10_OK = 0,
    PA10_EINVAL = -1,      /**< invalid argument (NULL pointer, bad axis, bad flag value) */
    PA10_ESTATE = -2,      /**< call not allowed in the current state; nothing changed */
    PA10_ESHORT = -3,      /**< input buffer shorter than the message needs */
    PA10_ELONG = -4,       /**< input longer than the message may be */
    PA10_ECMD = -5,        /**< wrong or unknown command character */
    PA10_ESEQ = -6,        /**< sequence number not the one sent */
    PA10_ECOUNT = -7,      /**< ARCNET page COUNT field inconsistent */
    PA10_ENOSPC = -8,      /**< output buffer too small */
    PA10_ERANGE = -9,      /**< value out of its allowed range */
    PA10_ENONFINITE = -10, /**< NaN or infinity where a finite number is needed */
    PA10_ETIMEDOUT = -11,  /**< no reply before the deadline */
    PA10_ELINK = -12,      /**< link declared lost */
    PA10_EFAULT = -13,     /**< the arm is in FAULT; only reset leaves it */
    PA10_EIO = -14,        /**< operating-system I/O error; see pa10_last_os_error() */
    PA10_ENOTSUP = -15,    /**< option or operation not supported by this transport */
    PA10_EURI = -16,       /**< malformed URI, unknown scheme or unknown option */
    PA10_EBUSY = -17,      /**< device already in use */
    PA10_EPROTO = -18,     /**< malformed frame (length, CRC, framing) */
    PA10_ERATE = -19,      /**< cycle rate outside what the transport or cabinet allows */
    PA10_ECONFIRM = -20,   /**< dangerous operation refused: confirmation missing */
    PA10_ECLOSED = -21,    /**< link closed by the peer */
    PA10_ECANCELED = -22,  /**< blocking call stopped by its callback */
    PA10_ECONFIG = -23,    /**< configuration error */
    PA10_ELENGTH = -24,    /**< payload length invalid for its command */
    PA10_EABI = -25        /**< caller built against another libpa10 (handle size or major version) */
} pa10_err_t;

/**
 * A short English sentence for an error code (0 and every pa10_err value);
 * "unknown error" for anything else. Returns a static string; thread-safe.
 */
PA10_API const char *pa10_strerror(int err);

/** The enum's name of an error code ("PA10_ESTATE"), or "PA10_E?" if unknown. */
PA10_API const char *pa10_errname(int err);

#ifdef __cplusplus
}
#endif

#endif

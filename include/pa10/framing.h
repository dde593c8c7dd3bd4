/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 byte-stream framing: how a PA10 payload travels over a serial
 * line (the `serial:` transport and pa10-sim's pseudo-terminal).
 *
 * One frame on the wire (docs/transports.md, "serial:"):
 *
 *     0x00  COBS( payload ‖ CRC-16 high byte ‖ CRC-16 low byte )  0x00
 *
 * The CRC is CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF,
 * no reflection, no final XOR; check value 0x29B1 over "123456789") over
 * the payload, sent most significant byte first. COBS (consistent overhead
 * byte stuffing) removes every 0x00 from the frame body, so 0x00 only ever
 * appears as a delimiter: a receiver that lost track resynchronises at the
 * next 0x00, whatever garbage came before. The leading delimiter ends any
 * garbage in front of a frame, so the frame after line noise survives.
 *
 * Everything here is pure and freestanding: no OS, no allocation, no
 * global state. Encoders never write past `cap`; the decoder never keeps
 * more than one frame. Thread-safety: the functions are reentrant; one
 * decoder object belongs to one thread at a time.
 */
#ifndef PA10_FRAMING_H
#define PA10_FRAMING_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <pa10/error.h>
#include <pa10/export.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The frame delimiter. */
#define PA10_FRAME_DELIM 0x00u
/** Bytes of CRC after the payload. */
#define PA10_FRAME_CRC_LEN 2u
/** Largest payload a frame carries (an ARCNET short packet's 253 bytes). */
#define PA10_FRAME_PAYLOAD_MAX 253u
/** Worst-case COBS output for n input bytes: one code byte per started block of 254. */
#define PA10_COBS_MAX(n) ((n) + 1u + (n) / 254u)
/** Worst-case wire bytes of one frame carrying n payload bytes (delimiters included). */
#define PA10_FRAME_MAX(n) (PA10_COBS_MAX((n) + PA10_FRAME_CRC_LEN) + 2u)
/** Worst-case wire bytes of any frame: PA10_FRAME_MAX(253) = 259. */
#define PA10_FRAME_WIRE_MAX PA10_FRAME_MAX(PA10_FRAME_PAYLOAD_MAX)

/**
 * CRC-16/CCITT-FALSE of `len` bytes, continuing from `crc` (start with
 * 0xFFFF). A NULL `buf` with len 0 returns `crc`. Pure.
 */
PA10_API uint16_t pa10_crc16_update(uint16_t crc, const uint8_t *buf, size_t len);

/** CRC-16/CCITT-FALSE of `len` bytes: pa10_crc16_update(0xFFFF, buf, len). Pure. */
PA10_API uint16_t pa10_crc16(const uint8_t *buf, size_t len);

/**
 * COBS-encode `len` bytes (any values) into `out` without delimiters.
 * The output contains no 0x00 and is at most PA10_COBS_MAX(len) bytes.
 * Returns the number of bytes written, PA10_EINVAL (NULL pointers) or
 * PA10_ENOSPC (the encoding does not fit in `cap`; out is then partly
 * written). Pure.
 */
PA10_API int pa10_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);

/**
 * Encode one frame: leading 0x00, COBS(payload ‖ CRC-16 big-endian),
 * trailing 0x00. `len` is 1..PA10_FRAME_PAYLOAD_MAX. Returns the number of
 * bytes written (at most PA10_FRAME_MAX(len)), PA10_EINVAL (NULL, len 0),
 * PA10_ELONG (len > 253) or PA10_ENOSPC (cap too small). Pure.
 */
PA10_API int pa10_frame_encode(const uint8_t *payload, size_t len, uint8_t *out, size_t cap);

/** What a decoder has seen. */
typedef struct pa10_frame_stats {
    uint64_t bytes;          /**< bytes fed */
    uint64_t frames;         /**< good frames delivered */
    uint64_t crc_errors;     /**< frames whose CRC did not match */
    uint64_t framing_errors; /**< frames ended inside a COBS block */
    uint64_t too_long;       /**< frames longer than 253 payload bytes + CRC */
    uint64_t too_short;      /**< non-empty frames shorter than 1 payload byte + CRC */
} pa10_frame_stats_t;

/** A streaming decoder. Caller-allocated; fields private (use the functions). */
typedef struct pa10_frame_decoder {
    uint8_t buf[PA10_FRAME_PAYLOAD_MAX + PA10_FRAME_CRC_LEN]; /* decoded bytes */
    uint16_t len;  /* decoded bytes in buf */
    uint16_t raw;  /* encoded bytes of the frame so far (saturates) */
    uint8_t code;  /* code byte of the current COBS block */
    uint8_t left;  /* data bytes still to come in the current block */
    bool overflow; /* the frame outgrew buf: discard it at its delimiter */
    pa10_frame_stats_t stats;
} pa10_frame_decoder_t;

/** Reset a decoder to "between frames" with zero statistics. Returns 0 or PA10_EINVAL. */
PA10_API int pa10_frame_decoder_init(pa10_frame_decoder_t *d);

/**
 * Feed one byte from the line. Returns:
 *   1  a good frame ended with this byte: *payload and *len give it (the
 *      CRC removed); the pointer is into the decoder and valid until the
 *      next call;
 *   0  no frame yet (also for an empty frame, i.e. two delimiters in a row);
 *   PA10_EPROTO  a frame ended with a CRC mismatch or inside a COBS block;
 *   PA10_ELONG   a frame longer than PA10_FRAME_PAYLOAD_MAX + CRC ended;
 *   PA10_ESHORT  a frame too short to hold a payload byte and the CRC ended;
 *   PA10_EINVAL  NULL argument.
 * Each error discards exactly one frame and is counted in the statistics;
 * the decoder is then between frames again. Pure apart from `d`.
 */
PA10_API int pa10_frame_decode_byte(pa10_frame_decoder_t *d, uint8_t byte,
                                    const uint8_t **payload, size_t *len);

/** The decoder's statistics. Returns 0 or PA10_EINVAL. */
PA10_API int pa10_frame_decoder_stats(const pa10_frame_decoder_t *d, pa10_frame_stats_t *st);

#ifdef __cplusplus
}
#endif

#endif

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 byte-stream framing (see <pa10/framing.h>, docs/transports.md):
 * 0x00, COBS(payload ‖ CRC-16/CCITT-FALSE big-endian), 0x00.
 * Pure, freestanding: no OS, no allocation, no global mutable state.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <pa10/framing.h>

PA10_API uint16_t pa10_crc16_update(uint16_t crc, const uint8_t *buf, size_t len)
{
    if (!buf)
        return crc;
    uint32_t c = crc;
    for (size_t i = 0; i < len; i++) {
        c ^= (uint32_t)buf[i] << 8;
        for (int b = 0; b < 8; b++)
            c = (c & 0x8000u) ? ((c << 1) ^ 0x1021u) : (c << 1);
        c &= 0xFFFFu;
    }
    return (uint16_t)c;
}

PA10_API uint16_t pa10_crc16(const uint8_t *buf, size_t len)
{
    return pa10_crc16_update(0xFFFFu, buf, len);
}

/*
 * COBS over the concatenation of two segments (a, then b). A block is a
 * code byte k (1..255) followed by k-1 non-zero bytes; k < 255 means a zero
 * followed in the input (the last block's zero is implied and dropped).
 */
static int cobs_two(const uint8_t *a, size_t na, const uint8_t *b, size_t nb, uint8_t *out,
                    size_t cap)
{
    if (cap < 1)
        return PA10_ENOSPC;
    size_t code_at = 0, o = 1;
    unsigned code = 1;
    for (size_t i = 0; i < na + nb; i++) {
        uint8_t c = i < na ? a[i] : b[i - na];
        if (c == 0) {
            out[code_at] = (uint8_t)code;
            if (o >= cap)
                return PA10_ENOSPC;
            code_at = o++;
            code = 1;
            continue;
        }
        if (o >= cap)
            return PA10_ENOSPC;
        out[o++] = c;
        /* A full block of 254 bytes ends without an implied zero; a new
         * block starts only if more input follows (the canonical form). */
        if (++code == 0xFFu && i + 1 < na + nb) {
            out[code_at] = (uint8_t)code;
            if (o >= cap)
                return PA10_ENOSPC;
            code_at = o++;
            code = 1;
        }
    }
    out[code_at] = (uint8_t)code;
    return (int)o;
}

PA10_API int pa10_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
    if (!out || (!in && len))
        return PA10_EINVAL;
    if (len > (size_t)0x7FFFFFFF / 2)
        return PA10_ELONG;
    return cobs_two(in, len, NULL, 0, out, cap);
}

PA10_API int pa10_frame_encode(const uint8_t *payload, size_t len, uint8_t *out, size_t cap)
{
    if (!payload || !out || len == 0)
        return PA10_EINVAL;
    if (len > PA10_FRAME_PAYLOAD_MAX)
        return PA10_ELONG;
    if (cap < 2)
        return PA10_ENOSPC;
    uint16_t crc = pa10_crc16(payload, len);
    const uint8_t tail[2] = {(uint8_t)(crc >> 8), (uint8_t)(crc & 0xFFu)};
    out[0] = PA10_FRAME_DELIM;
    int n = cobs_two(payload, len, tail, sizeof tail, out + 1, cap - 2);
    if (n < 0)
        return n;
    out[1 + (size_t)n] = PA10_FRAME_DELIM;
    return n + 2;
}

static void frame_reset(pa10_frame_decoder_t *d)
{
    d->len = 0;
    d->raw = 0;
    d->code = 0;
    d->left = 0;
    d->overflow = false;
}

PA10_API int pa10_frame_decoder_init(pa10_frame_decoder_t *d)
{
    if (!d)
        return PA10_EINVAL;
    memset(d, 0, sizeof *d);
    return PA10_OK;
}

static void put(pa10_frame_decoder_t *d, uint8_t c)
{
    if (d->len < sizeof d->buf)
        d->buf[d->len++] = c;
    else
        d->overflow = true;
}

/* A delimiter arrived: judge the frame collected so far. */
static int frame_end(pa10_frame_decoder_t *d, const uint8_t **payload, size_t *len)
{
    int r;
    if (d->overflow) {
        d->stats.too_long++;
        r = PA10_ELONG;
    } else if (d->left != 0) {
        d->stats.framing_errors++;
        r = PA10_EPROTO;
    } else if (d->len < 1 + PA10_FRAME_CRC_LEN) {
        d->stats.too_short++;
        r = PA10_ESHORT;
    } else if (pa10_crc16(d->buf, d->len) != 0) {
        /* The CRC over payload ‖ CRC (big-endian) is 0 exactly when it matches. */
        d->stats.crc_errors++;
        r = PA10_EPROTO;
    } else {
        d->stats.frames++;
        *payload = d->buf;
        *len = (size_t)d->len - PA10_FRAME_CRC_LEN;
        r = 1;
    }
    frame_reset(d);
    return r;
}

PA10_API int pa10_frame_decode_byte(pa10_frame_decoder_t *d, uint8_t byte,
                                    const uint8_t **payload, size_t *len)
{
    if (!d || !payload || !len)
        return PA10_EINVAL;
    d->stats.bytes++;
    if (byte == PA10_FRAME_DELIM)
        return d->raw == 0 ? 0 : frame_end(d, payload, len);
    if (d->raw < UINT16_MAX)
        d->raw++;
    if (d->left == 0) {
        /* A code byte. The block before it (if any) ended in a zero unless
         * it was a full 254-byte block. */
        if (d->raw > 1 && d->code != 0xFFu)
            put(d, 0);
        d->code = byte;
        d->left = (uint8_t)(byte - 1u);
    } else {
        put(d, byte);
        d->left--;
    }
    return 0;
}

PA10_API int pa10_frame_decoder_stats(const pa10_frame_decoder_t *d, pa10_frame_stats_t *st)
{
    if (!d || !st)
        return PA10_EINVAL;
    *st = d->stats;
    return PA10_OK;
}

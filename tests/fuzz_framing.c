/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Fuzz target for the serial framing (src/framing.c).
 *
 * 1. The input goes byte by byte through the streaming decoder. Every good
 *    frame must be 1..253 bytes and must survive encode + decode unchanged;
 *    the statistics must add up (every delimiter ends at most one frame).
 * 2. The input (up to 253 bytes) is encoded as a frame and as plain COBS;
 *    the frame must decode back to the input, and the encodings must stay
 *    within their worst-case bounds with no 0x00 inside.
 * Any broken invariant calls abort().
 *
 * Linked with tests/fuzz_main.c it replays tests/corpus/fuzz_framing/ in
 * `make check`; `make fuzz` links it with libFuzzer.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <pa10/error.h>
#include <pa10/framing.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CHECK(cond)      \
    do {                 \
        if (!(cond))     \
            abort();     \
    } while (0)

/* Decode `wire` in one pass; return the number of good frames, copying the last. */
static int decode_all(const uint8_t *wire, size_t n, uint8_t *last, size_t *last_len)
{
    pa10_frame_decoder_t d;
    CHECK(pa10_frame_decoder_init(&d) == PA10_OK);
    int frames = 0;
    for (size_t i = 0; i < n; i++) {
        const uint8_t *p = NULL;
        size_t len = 0;
        int r = pa10_frame_decode_byte(&d, wire[i], &p, &len);
        CHECK(r == 1 || r == 0 || r == PA10_EPROTO || r == PA10_ELONG || r == PA10_ESHORT);
        if (r != 0)
            CHECK(wire[i] == PA10_FRAME_DELIM);
        if (r == 1) {
            CHECK(p != NULL && len >= 1 && len <= PA10_FRAME_PAYLOAD_MAX);
            memcpy(last, p, len);
            *last_len = len;
            frames++;
        }
    }
    return frames;
}

static void check_roundtrip(const uint8_t *p, size_t n)
{
    uint8_t wire[PA10_FRAME_WIRE_MAX];
    int w = pa10_frame_encode(p, n, wire, sizeof wire);
    CHECK(w > 0 && (size_t)w <= PA10_FRAME_MAX(n));
    CHECK(wire[0] == 0 && wire[w - 1] == 0);
    for (int i = 1; i < w - 1; i++)
        CHECK(wire[i] != 0);
    uint8_t back[PA10_FRAME_PAYLOAD_MAX];
    size_t bl = 0;
    CHECK(decode_all(wire, (size_t)w, back, &bl) == 1);
    CHECK(bl == n && memcmp(back, p, n) == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* 1: the decoder over arbitrary bytes. */
    pa10_frame_decoder_t d;
    CHECK(pa10_frame_decoder_init(&d) == PA10_OK);
    uint64_t delims = 0, results = 0;
    for (size_t i = 0; i < size; i++) {
        const uint8_t *p = NULL;
        size_t len = 0;
        if (data[i] == 0)
            delims++;
        int r = pa10_frame_decode_byte(&d, data[i], &p, &len);
        if (r != 0)
            results++;
        if (r == 1) {
            uint8_t copy[PA10_FRAME_PAYLOAD_MAX];
            CHECK(len >= 1 && len <= sizeof copy);
            memcpy(copy, p, len);
            check_roundtrip(copy, len);
        }
    }
    pa10_frame_stats_t st;
    CHECK(pa10_frame_decoder_stats(&d, &st) == PA10_OK);
    CHECK(st.bytes == size);
    CHECK(st.frames + st.crc_errors + st.framing_errors + st.too_long + st.too_short == results);
    CHECK(results <= delims);

    /* 2: the input as a payload. */
    if (size >= 1 && size <= PA10_FRAME_PAYLOAD_MAX)
        check_roundtrip(data, size);
    uint8_t cobs[PA10_COBS_MAX(1024u)];
    if (size <= 1024) {
        int n = pa10_cobs_encode(data, size, cobs, sizeof cobs);
        CHECK(n > 0 && (size_t)n <= PA10_COBS_MAX(size));
        for (int i = 0; i < n; i++)
            CHECK(cobs[i] != 0);
    }
    return 0;
}

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Unit tests of the serial framing (src/framing.c, <pa10/framing.h>):
 * CRC-16/CCITT-FALSE, COBS, frame encoder and the streaming decoder.
 *
 * Expected bytes are worked out by hand from the definitions in
 * docs/transports.md ("serial:"): CRC-16/CCITT-FALSE is polynomial 0x1021,
 * initial value 0xFFFF, no reflection, no final XOR, sent high byte first;
 * COBS replaces each zero by the distance to the next one (code byte k =
 * k-1 data bytes follow; k < 0xFF means a zero followed), a 254-byte block
 * gets code 0xFF and no zero. The arithmetic is in the comments.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdlib.h>
#include <string.h>

#include <pa10/error.h>
#include <pa10/framing.h>

#define ARRAY_LEN(a) (sizeof(a) / sizeof((a)[0]))

/* Feed bytes one at a time; collect the results. Returns the number of good
 * frames; the last good frame is copied to `last` (if not NULL). */
typedef struct feed_result {
    int frames;
    int errors;
    int last_error;
    uint8_t last[PA10_FRAME_PAYLOAD_MAX];
    size_t last_len;
    size_t first_frame_at; /* index of the byte that completed the first frame, or SIZE_MAX */
} feed_result_t;

static void feed(pa10_frame_decoder_t *d, const uint8_t *bytes, size_t n, feed_result_t *r)
{
    memset(r, 0, sizeof *r);
    r->first_frame_at = SIZE_MAX;
    for (size_t i = 0; i < n; i++) {
        const uint8_t *p = NULL;
        size_t len = 0;
        int rc = pa10_frame_decode_byte(d, bytes[i], &p, &len);
        if (rc == 1) {
            assert_non_null(p);
            assert_true(len >= 1 && len <= PA10_FRAME_PAYLOAD_MAX);
            r->frames++;
            memcpy(r->last, p, len);
            r->last_len = len;
            if (r->first_frame_at == SIZE_MAX)
                r->first_frame_at = i;
        } else if (rc < 0) {
            r->errors++;
            r->last_error = rc;
        } else {
            assert_int_equal(rc, 0);
        }
    }
}

/* ---- CRC ------------------------------------------------------------------ */

static void test_crc_check_value(void **state)
{
    (void)state;
    /* The catalogue check value of CRC-16/CCITT-FALSE over ASCII "123456789". */
    const uint8_t s[] = "123456789";
    assert_int_equal(pa10_crc16(s, 9), 0x29B1);
    /* Nothing fed: the initial value. */
    assert_int_equal(pa10_crc16(s, 0), 0xFFFF);
    assert_int_equal(pa10_crc16(NULL, 0), 0xFFFF);
    /* In pieces, the same. */
    uint16_t c = pa10_crc16_update(0xFFFF, s, 4);
    assert_int_equal(pa10_crc16_update(c, s + 4, 5), 0x29B1);
}

static void test_crc_by_hand(void **state)
{
    (void)state;
    /*
     * One byte 0x00: crc = 0xFFFF ^ (0x00 << 8) = 0xFFFF, then 8 steps
     * (top bit set: shift left, XOR 0x1021; clear: shift left):
     *   FFFF -> FFFE^1021 = EFDF -> DFBE^1021 = CF9F -> 9F3E^1021 = 8F1F
     *   -> 1E3E^1021 = 0E1F -> 1C3E -> 387C -> 70F8 -> E1F0
     */
    const uint8_t z[] = {0x00};
    assert_int_equal(pa10_crc16(z, 1), 0xE1F0);
    /*
     * 06 53 (an S command, sequence 6):
     *   0xFFFF ^ 0x0600 = F9FF -> E3DF -> D79F -> BF1F -> 6E1F -> DC3E
     *   -> A85D -> 409B -> 8136;   8136 ^ 5300 = D236 -> B44D -> 78BB
     *   -> F176 -> F2CD -> F5BB -> FB57 -> E68F -> DD3F
     */
    const uint8_t s6[] = {0x06, 0x53};
    assert_int_equal(pa10_crc16(s6, 2), 0xDD3F);
    /* A message followed by its CRC, high byte first, has CRC 0 (the decoder's check). */
    const uint8_t s6c[] = {0x06, 0x53, 0xDD, 0x3F};
    assert_int_equal(pa10_crc16(s6c, 4), 0x0000);
}

/* ---- COBS ------------------------------------------------------------------ */

static void check_cobs(const uint8_t *in, size_t n, const uint8_t *want, size_t wn)
{
    uint8_t out[600];
    int r = pa10_cobs_encode(in, n, out, sizeof out);
    assert_int_equal(r, (int)wn);
    assert_memory_equal(out, want, wn);
    for (size_t i = 0; i < wn; i++)
        assert_int_not_equal(out[i], 0);
    assert_true(wn <= PA10_COBS_MAX(n));
    /* Exactly enough room works, one byte less does not. */
    assert_int_equal(pa10_cobs_encode(in, n, out, wn), (int)wn);
    assert_int_equal(pa10_cobs_encode(in, n, out, wn - 1), PA10_ENOSPC);
}

static void test_cobs_vectors(void **state)
{
    (void)state;
    /* Empty input: one block of 0 bytes: 01. */
    check_cobs(NULL, 0, (const uint8_t[]){0x01}, 1);
    /* 00: block "" then zero, final block "": 01 01. */
    check_cobs((const uint8_t[]){0x00}, 1, (const uint8_t[]){0x01, 0x01}, 2);
    /* 00 00: 01 01 01. */
    check_cobs((const uint8_t[]){0x00, 0x00}, 2, (const uint8_t[]){0x01, 0x01, 0x01}, 3);
    /* 11 22 00 33: "11 22" then zero (code 3), "33" (code 2): 03 11 22 02 33. */
    check_cobs((const uint8_t[]){0x11, 0x22, 0x00, 0x33}, 4,
               (const uint8_t[]){0x03, 0x11, 0x22, 0x02, 0x33}, 5);
    /* 11 22 33 44: one block of 4: 05 11 22 33 44. */
    check_cobs((const uint8_t[]){0x11, 0x22, 0x33, 0x44}, 4,
               (const uint8_t[]){0x05, 0x11, 0x22, 0x33, 0x44}, 5);
    /* 11 00 00 00: 02 11, 01, 01, 01. */
    check_cobs((const uint8_t[]){0x11, 0x00, 0x00, 0x00}, 4,
               (const uint8_t[]){0x02, 0x11, 0x01, 0x01, 0x01}, 5);

    /* 01 02 .. FE (254 bytes): one full block FF 01 .. FE and nothing else (255 bytes). */
    uint8_t in[256], want[260];
    for (int i = 0; i < 254; i++)
        in[i] = (uint8_t)(i + 1);
    want[0] = 0xFF;
    memcpy(want + 1, in, 254);
    check_cobs(in, 254, want, 255);
    /* 00 01 .. FE (255 bytes): 01 (the zero), then FF 01 .. FE (256 bytes). */
    uint8_t in2[256];
    in2[0] = 0;
    memcpy(in2 + 1, in, 254);
    want[0] = 0x01;
    want[1] = 0xFF;
    memcpy(want + 2, in, 254);
    check_cobs(in2, 255, want, 256);
    /* 01 .. FE FF (255 bytes): FF 01 .. FE, then 02 FF (257 bytes = 255 + 1 + 255/254). */
    in[254] = 0xFF;
    want[0] = 0xFF;
    memcpy(want + 1, in, 254);
    want[255] = 0x02;
    want[256] = 0xFF;
    check_cobs(in, 255, want, 257);
    assert_int_equal(PA10_COBS_MAX(255u), 257);
}

static void test_cobs_errors(void **state)
{
    (void)state;
    uint8_t out[8];
    assert_int_equal(pa10_cobs_encode(NULL, 1, out, sizeof out), PA10_EINVAL);
    assert_int_equal(pa10_cobs_encode((const uint8_t[]){1}, 1, NULL, 8), PA10_EINVAL);
    assert_int_equal(pa10_cobs_encode(NULL, 0, out, 0), PA10_ENOSPC);
}

/* ---- frame encoder ---------------------------------------------------------- */

static void test_frame_encode_s(void **state)
{
    (void)state;
    /* S, sequence 6: payload 06 53, CRC DD3F (see test_crc_by_hand); body
     * 06 53 DD 3F has no zero: COBS 05 06 53 DD 3F; delimiters around it. */
    const uint8_t p[] = {0x06, 0x53};
    const uint8_t want[] = {0x00, 0x05, 0x06, 0x53, 0xDD, 0x3F, 0x00};
    uint8_t out[16];
    assert_int_equal(pa10_frame_encode(p, 2, out, sizeof out), 7);
    assert_memory_equal(out, want, 7);
    assert_int_equal(pa10_frame_encode(p, 2, out, 7), 7);
    assert_int_equal(pa10_frame_encode(p, 2, out, 6), PA10_ENOSPC);
    assert_int_equal(PA10_FRAME_MAX(2u), 7);
}

static void test_frame_encode_zero_crc_byte(void **state)
{
    (void)state;
    /* One byte 0x00: CRC E1F0 (test_crc_by_hand); body 00 E1 F0:
     * COBS: zero first -> 01, then "E1 F0" -> 03 E1 F0. Frame: 00 01 03 E1 F0 00. */
    const uint8_t p[] = {0x00};
    const uint8_t want[] = {0x00, 0x01, 0x03, 0xE1, 0xF0, 0x00};
    uint8_t out[16];
    assert_int_equal(pa10_frame_encode(p, 1, out, sizeof out), 6);
    assert_memory_equal(out, want, 6);
}

static void test_frame_encode_errors(void **state)
{
    (void)state;
    uint8_t p[254] = {1}, out[300];
    assert_int_equal(pa10_frame_encode(p, 0, out, sizeof out), PA10_EINVAL);
    assert_int_equal(pa10_frame_encode(NULL, 2, out, sizeof out), PA10_EINVAL);
    assert_int_equal(pa10_frame_encode(p, 2, NULL, 10), PA10_EINVAL);
    assert_int_equal(pa10_frame_encode(p, 254, out, sizeof out), PA10_ELONG);
    assert_int_equal(pa10_frame_encode(p, 2, out, 1), PA10_ENOSPC);
}

static void test_frame_budget_sizes(void **state)
{
    (void)state;
    /* The bit budget in docs/transports.md: a 46-byte C command and an
     * 84-byte reply, worst case: 46+2 CRC = 48 -> COBS 49 -> +2 delimiters = 51;
     * 84+2 = 86 -> 87 -> 89; the largest, 253+2 = 255 -> 257 -> 259. */
    assert_int_equal(PA10_FRAME_MAX(46u), 51);
    assert_int_equal(PA10_FRAME_MAX(84u), 89);
    assert_int_equal(PA10_FRAME_WIRE_MAX, 259);
    /* A C-command-sized payload with zeros everywhere stays within 51. */
    uint8_t p[46], out[64];
    memset(p, 0, sizeof p);
    int n = pa10_frame_encode(p, sizeof p, out, sizeof out);
    assert_true(n > 0 && n <= 51);
}

/* ---- decoder ----------------------------------------------------------------- */

static void test_decode_byte_by_byte(void **state)
{
    (void)state;
    pa10_frame_decoder_t d;
    assert_int_equal(pa10_frame_decoder_init(&d), 0);
    const uint8_t f[] = {0x00, 0x05, 0x06, 0x53, 0xDD, 0x3F, 0x00};
    feed_result_t r;
    feed(&d, f, sizeof f, &r);
    assert_int_equal(r.frames, 1);
    assert_int_equal(r.errors, 0);
    assert_int_equal(r.first_frame_at, 6); /* only the trailing delimiter completes it */
    assert_int_equal(r.last_len, 2);
    assert_int_equal(r.last[0], 0x06);
    assert_int_equal(r.last[1], 0x53);
    pa10_frame_stats_t st;
    assert_int_equal(pa10_frame_decoder_stats(&d, &st), 0);
    assert_int_equal(st.bytes, 7);
    assert_int_equal(st.frames, 1);
    assert_int_equal(st.crc_errors + st.framing_errors + st.too_long + st.too_short, 0);

    /* The frame with a zero in the payload, by hand above. */
    const uint8_t g[] = {0x00, 0x01, 0x03, 0xE1, 0xF0, 0x00};
    feed(&d, g, sizeof g, &r);
    assert_int_equal(r.frames, 1);
    assert_int_equal(r.last_len, 1);
    assert_int_equal(r.last[0], 0x00);
}

static void roundtrip(const uint8_t *p, size_t n)
{
    uint8_t wire[PA10_FRAME_WIRE_MAX];
    int w = pa10_frame_encode(p, n, wire, sizeof wire);
    assert_true(w > 0);
    assert_true((size_t)w <= PA10_FRAME_MAX(n));
    assert_int_equal(wire[0], 0);
    assert_int_equal(wire[w - 1], 0);
    for (int i = 1; i < w - 1; i++)
        assert_int_not_equal(wire[i], 0);
    pa10_frame_decoder_t d;
    pa10_frame_decoder_init(&d);
    feed_result_t r;
    feed(&d, wire, (size_t)w, &r);
    assert_int_equal(r.frames, 1);
    assert_int_equal(r.errors, 0);
    assert_int_equal(r.first_frame_at, (size_t)w - 1);
    assert_int_equal(r.last_len, n);
    assert_memory_equal(r.last, p, n);
}

static void test_every_byte_value(void **state)
{
    (void)state;
    for (unsigned v = 0; v < 256; v++) {
        uint8_t p[5] = {(uint8_t)v, (uint8_t)v, (uint8_t)v, (uint8_t)v, (uint8_t)v};
        roundtrip(p, 1);
        roundtrip(p, 2);
        roundtrip(p, 5);
    }
    /* All 253 lengths, with zeros and 0xFF spread through them. */
    uint8_t big[PA10_FRAME_PAYLOAD_MAX];
    for (size_t i = 0; i < sizeof big; i++)
        big[i] = (uint8_t)(i * 37u + (i % 5 == 0 ? 0u : 1u));
    for (size_t n = 1; n <= sizeof big; n++)
        roundtrip(big, n);
}

static void test_max_length(void **state)
{
    (void)state;
    /* 253 non-zero bytes + 2 CRC bytes = 255 bytes: two COBS blocks (254 + 1). */
    uint8_t p[PA10_FRAME_PAYLOAD_MAX];
    memset(p, 0x5A, sizeof p);
    roundtrip(p, sizeof p);
    memset(p, 0x00, sizeof p);
    roundtrip(p, sizeof p);

    /* A frame body decoding to 256 bytes (one too many): 0xFF + 254 bytes,
     * then 03 + 2 bytes = 256 decoded. Too long; the next frame is fine. */
    uint8_t wire[300];
    size_t k = 0;
    wire[k++] = 0x00;
    wire[k++] = 0xFF;
    for (int i = 0; i < 254; i++)
        wire[k++] = 0x11;
    wire[k++] = 0x03;
    wire[k++] = 0x22;
    wire[k++] = 0x33;
    wire[k++] = 0x00;
    const uint8_t good[] = {0x00, 0x05, 0x06, 0x53, 0xDD, 0x3F, 0x00};
    memcpy(wire + k, good, sizeof good);
    k += sizeof good;
    pa10_frame_decoder_t d;
    pa10_frame_decoder_init(&d);
    feed_result_t r;
    feed(&d, wire, k, &r);
    assert_int_equal(r.errors, 1);
    assert_int_equal(r.last_error, PA10_ELONG);
    assert_int_equal(r.frames, 1);
    assert_int_equal(r.last_len, 2);
    pa10_frame_stats_t st;
    pa10_frame_decoder_stats(&d, &st);
    assert_int_equal(st.too_long, 1);
}

static void test_resync_after_garbage(void **state)
{
    (void)state;
    const uint8_t good[] = {0x00, 0x05, 0x06, 0x53, 0xDD, 0x3F, 0x00};
    pa10_frame_decoder_t d;
    pa10_frame_decoder_init(&d);
    feed_result_t r;

    /* Line noise before a frame: the frame's leading delimiter closes the
     * noise as one bad frame, and the frame itself survives. */
    uint8_t wire[64];
    const uint8_t noise[] = {0x37, 0x91, 0x02, 0xFE, 0x44};
    memcpy(wire, noise, sizeof noise);
    memcpy(wire + sizeof noise, good, sizeof good);
    feed(&d, wire, sizeof noise + sizeof good, &r);
    assert_int_equal(r.errors, 1);
    assert_int_equal(r.frames, 1);
    assert_int_equal(r.last[1], 0x53);

    /* Noise glued to a frame with no delimiter between them: that frame is
     * lost (one error), the next one is fine. */
    size_t k = 0;
    memcpy(wire, noise, sizeof noise);
    k = sizeof noise;
    memcpy(wire + k, good + 1, sizeof good - 1);
    k += sizeof good - 1;
    memcpy(wire + k, good, sizeof good);
    k += sizeof good;
    pa10_frame_decoder_init(&d);
    feed(&d, wire, k, &r);
    assert_int_equal(r.errors, 1);
    assert_int_equal(r.frames, 1);
    assert_int_equal(r.first_frame_at, k - 1);

    /* Runs of delimiters are empty frames: ignored, not errors. */
    const uint8_t zeros[] = {0, 0, 0, 0};
    pa10_frame_decoder_init(&d);
    feed(&d, zeros, sizeof zeros, &r);
    assert_int_equal(r.frames + r.errors, 0);
}

static void test_crc_errors_every_bit(void **state)
{
    (void)state;
    /* A C-command-sized payload; flip every bit of the frame body in turn.
     * Never a good frame; at least one error each time; the decoder is in
     * step for the next good frame. */
    uint8_t p[46];
    for (size_t i = 0; i < sizeof p; i++)
        p[i] = (uint8_t)(0x30 + i * 3);
    p[0] = 5;
    p[1] = 'C';
    p[10] = 0;
    p[11] = 0;
    uint8_t wire[PA10_FRAME_WIRE_MAX];
    int w = pa10_frame_encode(p, sizeof p, wire, sizeof wire);
    assert_true(w > 0);
    pa10_frame_decoder_t d;
    pa10_frame_decoder_init(&d);
    for (int byte = 1; byte < w - 1; byte++) {
        for (int bit = 0; bit < 8; bit++) {
            uint8_t bad[PA10_FRAME_WIRE_MAX];
            memcpy(bad, wire, (size_t)w);
            bad[byte] ^= (uint8_t)(1u << bit);
            feed_result_t r;
            feed(&d, bad, (size_t)w, &r);
            assert_int_equal(r.frames, 0);
            assert_true(r.errors >= 1);
            feed(&d, wire, (size_t)w, &r);
            assert_int_equal(r.frames, 1);
            assert_int_equal(r.errors, 0);
            assert_memory_equal(r.last, p, sizeof p);
        }
    }
    pa10_frame_stats_t st;
    pa10_frame_decoder_stats(&d, &st);
    assert_true(st.crc_errors > 0);
    assert_true(st.framing_errors > 0);
    assert_int_equal(st.frames, (uint64_t)(w - 2) * 8);
}

static void test_truncated_and_short(void **state)
{
    (void)state;
    pa10_frame_decoder_t d;
    pa10_frame_decoder_init(&d);
    feed_result_t r;
    /* A block announcing 4 data bytes (code 05) cut after 2: framing error. */
    const uint8_t cut[] = {0x00, 0x05, 0x06, 0x53, 0x00};
    feed(&d, cut, sizeof cut, &r);
    assert_int_equal(r.errors, 1);
    assert_int_equal(r.last_error, PA10_EPROTO);
    /* Bodies decoding to 0, 1 and 2 bytes: too short for a payload byte + CRC. */
    const uint8_t s0[] = {0x00, 0x01, 0x00};
    const uint8_t s1[] = {0x00, 0x02, 0x41, 0x00};
    const uint8_t s2[] = {0x00, 0x03, 0x41, 0x42, 0x00};
    feed(&d, s0, sizeof s0, &r);
    assert_int_equal(r.last_error, PA10_ESHORT);
    feed(&d, s1, sizeof s1, &r);
    assert_int_equal(r.last_error, PA10_ESHORT);
    feed(&d, s2, sizeof s2, &r);
    assert_int_equal(r.last_error, PA10_ESHORT);
    /* Right length, wrong CRC: 06 53 DD 3E. */
    const uint8_t bad[] = {0x00, 0x05, 0x06, 0x53, 0xDD, 0x3E, 0x00};
    feed(&d, bad, sizeof bad, &r);
    assert_int_equal(r.errors, 1);
    assert_int_equal(r.last_error, PA10_EPROTO);
    pa10_frame_stats_t st;
    pa10_frame_decoder_stats(&d, &st);
    assert_int_equal(st.framing_errors, 1);
    assert_int_equal(st.too_short, 3);
    assert_int_equal(st.crc_errors, 1);
    assert_int_equal(st.frames, 0);
}

static void test_back_to_back_frames(void **state)
{
    (void)state;
    /* Two frames in one buffer, as a read() may return them. */
    uint8_t wire[2 * PA10_FRAME_WIRE_MAX];
    const uint8_t a[] = {1, 'S'}, b[] = {2, 'E'};
    int n1 = pa10_frame_encode(a, 2, wire, sizeof wire);
    int n2 = pa10_frame_encode(b, 2, wire + n1, sizeof wire - (size_t)n1);
    assert_true(n1 > 0 && n2 > 0);
    pa10_frame_decoder_t d;
    pa10_frame_decoder_init(&d);
    feed_result_t r;
    feed(&d, wire, (size_t)(n1 + n2), &r);
    assert_int_equal(r.frames, 2);
    assert_int_equal(r.first_frame_at, (size_t)n1 - 1);
    assert_int_equal(r.last[1], 'E');
}

static void test_null_args(void **state)
{
    (void)state;
    pa10_frame_decoder_t d;
    const uint8_t *p;
    size_t n;
    pa10_frame_stats_t st;
    assert_int_equal(pa10_frame_decoder_init(NULL), PA10_EINVAL);
    pa10_frame_decoder_init(&d);
    assert_int_equal(pa10_frame_decode_byte(NULL, 0, &p, &n), PA10_EINVAL);
    assert_int_equal(pa10_frame_decode_byte(&d, 0, NULL, &n), PA10_EINVAL);
    assert_int_equal(pa10_frame_decode_byte(&d, 0, &p, NULL), PA10_EINVAL);
    assert_int_equal(pa10_frame_decoder_stats(NULL, &st), PA10_EINVAL);
    assert_int_equal(pa10_frame_decoder_stats(&d, NULL), PA10_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_check_value),
        cmocka_unit_test(test_crc_by_hand),
        cmocka_unit_test(test_cobs_vectors),
        cmocka_unit_test(test_cobs_errors),
        cmocka_unit_test(test_frame_encode_s),
        cmocka_unit_test(test_frame_encode_zero_crc_byte),
        cmocka_unit_test(test_frame_encode_errors),
        cmocka_unit_test(test_frame_budget_sizes),
        cmocka_unit_test(test_decode_byte_by_byte),
        cmocka_unit_test(test_every_byte_value),
        cmocka_unit_test(test_max_length),
        cmocka_unit_test(test_resync_after_garbage),
        cmocka_unit_test(test_crc_errors_every_bit),
        cmocka_unit_test(test_truncated_and_short),
        cmocka_unit_test(test_back_to_back_frames),
        cmocka_unit_test(test_null_args),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

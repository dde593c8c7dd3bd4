/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Unit tests of the protocol codec (src/proto.c).
 *
 * Every expected byte below was computed by hand from the wire format in
 * docs/protocol.md (big-endian; speed 5000 counts per rad/s; angle 819200
 * counts per revolution; torque 4096 counts = rated torque), with the
 * arithmetic in a comment next to it. Decoders are fed exact-size heap
 * copies, so an over-read shows up under ASan and valgrind.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <pa10/error.h>
#include <pa10/proto.h>

#define PI 3.14159265358979323846
#define DEG(d) ((d) * PI / 180.0)
#define ARRAY_LEN(a) (sizeof(a) / sizeof((a)[0]))

/* ---- helpers ----------------------------------------------------------- */

static void assert_near(double got, double want, double eps, int line)
{
    if (!(fabs(got - want) <= eps)) {
        print_error("line %d: got %.17g, want %.17g (eps %g)\n", line, got, want, eps);
        fail();
    }
}
#define ASSERT_NEAR(got, want, eps) assert_near((got), (want), (eps), __LINE__)

/* An exact-size heap copy: reading one byte past it is caught by ASan/valgrind. */
static uint8_t *dup_exact(const uint8_t *src, size_t len)
{
    uint8_t *p = malloc(len ? len : 1);
    assert_non_null(p);
    if (len)
        memcpy(p, src, len);
    return p;
}

static int dec_c_reply(const uint8_t *src, size_t len, uint8_t seq, pa10_reply_c_t *out)
{
    uint8_t *p = dup_exact(src, len);
    int rc = pa10_decode_c_reply(p, len, seq, out);
    free(p);
    return rc;
}

static int dec_short(const uint8_t *src, size_t len, uint8_t seq, char cmd)
{
    uint8_t *p = dup_exact(src, len);
    int rc = pa10_decode_short_reply(p, len, seq, cmd);
    free(p);
    return rc;
}

static int dec_cmd(const uint8_t *src, size_t len, pa10_cmd_t *out)
{
    uint8_t *p = dup_exact(src, len);
    int rc = pa10_decode_cmd(p, len, out);
    free(p);
    return rc;
}

/* Deterministic xorshift32, fixed seed per test. */
static uint32_t rng_next(uint32_t *s)
{
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *s = x;
    return x;
}

/* ---- the worked examples ---------------------------------------------- */

/* C command, seq 5, word 0x0002 (servo on, brake off, speed mode), torque 0. */
static const uint8_t vec_c_cmd[PA10_LEN_C] = {
    0x05, 0x43,
    0x00, 0x02, 0x00, 0x00, 0x01, 0xf4, /* S1  0.1   * 5000 =    500 = 0x01f4 */
    0x00, 0x02, 0x00, 0x00, 0xfb, 0x1e, /* S2 -0.25  * 5000 =  -1250 = 0x10000-1250 = 0xfb1e */
    0x00, 0x02, 0x00, 0x00, 0x00, 0x00, /* S3  0.0 */
    0x00, 0x02, 0x00, 0x00, 0x13, 0x88, /* E1  1.0   * 5000 =   5000 = 0x1388 */
    0x00, 0x02, 0x00, 0x00, 0xd8, 0xf0, /* E2 -2.0   * 5000 = -10000 = 0xd8f0 */
    0x00, 0x02, 0x00, 0x00, 0x7a, 0xb8, /* W1 6.2831853 * 5000 = 31415.93 -> 31416 = 0x7ab8 */
    0x00, 0x02, 0x00, 0x00, 0x80, 0x01, /* W2 -6.6 * 5000 = -33000 -> -32767 = 0x8001 */
    0x00, 0x00,                         /* trailing word */
};

static const double vec_c_speeds[PA10_AXES] = {0.1, -0.25, 0.0, 1.0, -2.0, 6.2831853, -6.6};

/* C reply, seq 5, 74 bytes. */
static const uint8_t vec_c_reply[PA10_LEN_C_REPLY] = {
    0x05, 0x43,
    /* S1 0x0000,   10.0 deg = 22755.6 -> 22756 = 0x000058e4, 500, 100 */
    0x00, 0x00, 0x00, 0x00, 0x58, 0xe4, 0x01, 0xf4, 0x00, 0x64,
    /* S2 0x0000,  -45.0 deg = -102400 = 0xfffe7000, -1250, -100 = 0xff9c */
    0x00, 0x00, 0xff, 0xfe, 0x70, 0x00, 0xfb, 0x1e, 0xff, 0x9c,
    /* S3 0x8000 servo power off, 0, 0, 0 */
    0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    /* E1 0x0001 positive limit, 90.0 deg = 204800 = 0x00032000, 5000, 4096 */
    0x00, 0x01, 0x00, 0x03, 0x20, 0x00, 0x13, 0x88, 0x10, 0x00,
    /* E2 0x00f0 alarm 0x0f, -120.5 deg = -274204.4 -> -274204 = 0xfffbd0e4, -10000, -4096 */
    0x00, 0xf0, 0xff, 0xfb, 0xd0, 0xe4, 0xd8, 0xf0, 0xf0, 0x00,
    /* W1 0x0000, 165.0 deg = 375466.7 -> 375467 = 0x0005baab, 0, 0 */
    0x00, 0x00, 0x00, 0x05, 0xba, 0xab, 0x00, 0x00, 0x00, 0x00,
    /* W2 0x0002 negative limit, -255.0 deg = -580266.7 -> -580267 = 0xfff72555, 0, 1 */
    0x00, 0x02, 0xff, 0xf7, 0x25, 0x55, 0x00, 0x00, 0x00, 0x01,
    /* comm-CPU status 0x0001: dead-man switch closed */
    0x00, 0x01,
};

/* The hand-computed 84-byte reply (inputs present), seq 0x7f. */
static const uint8_t vec_c_reply_ext[PA10_LEN_C_REPLY_EXT] = {
    0x7f, 0x43,
    /* S1 0x4003, INT32_MAX = 0x7fffffff, 32767 = 0x7fff, -32767 = 0x8001 */
    0x40, 0x03, 0x7f, 0xff, 0xff, 0xff, 0x7f, 0xff, 0x80, 0x01,
    /* S2 0x8ff0 (servo off, alarm 0xff), -2147483647 = 0x80000001, -32768 = 0x8000, 258 = 0x0102 */
    0x8f, 0xf0, 0x80, 0x00, 0x00, 0x01, 0x80, 0x00, 0x01, 0x02,
    /* S3 0x0110 (alarm 0x11), -1 = 0xffffffff, -1 = 0xffff, 1 */
    0x01, 0x10, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x00, 0x01,
    /* E1 0x0000, 0x12345678 = 305419896, 0x1234 = 4660, 0xedcc = 60876 - 65536 = -4660 */
    0x00, 0x00, 0x12, 0x34, 0x56, 0x78, 0x12, 0x34, 0xed, 0xcc,
    /* E2 0x0130 (alarm 0x13), -305419896 = ~0x12345678 + 1 = 0xedcba988, 256, -256 = 0xff00 */
    0x01, 0x30, 0xed, 0xcb, 0xa9, 0x88, 0x01, 0x00, 0xff, 0x00,
    /* W1 0x00a0 (alarm 0x0a), 819200 = 12 * 65536 + 32768 = 0x000c8000, 5000, 4096 */
    0x00, 0xa0, 0x00, 0x0c, 0x80, 0x00, 0x13, 0x88, 0x10, 0x00,
    /* W2 0x8000, INT32_MIN = 0x80000000, 0, 0 */
    0x80, 0x00, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    /* comm-CPU 0x305d = 0x1000 | 0x2000 | 0x0008 | 0x0004 | 0x0001 | (0x05 << 4) */
    0x30, 0x5d,
    /* digital inputs 0x00a5 */
    0x00, 0xa5,
    /* analog inputs 0x0000 0x0fff 0x1234 0xffff */
    0x00, 0x00, 0x0f, 0xff, 0x12, 0x34, 0xff, 0xff,
};

/* ---- C command -------------------------------------------------------- */

static void test_c_command_vector(void **state)
{
    (void)state;
    pa10_cmd_c_t c;
    memset(&c, 0, sizeof c);
    c.seq = 5;
    for (size_t i = 0; i < PA10_AXES; i++) {
        c.axis[i].word = PA10_WORD_VELOCITY;
        c.axis[i].speed = pa10_speed_to_counts(vec_c_speeds[i]);
    }
    /* The counts themselves. */
    assert_int_equal(c.axis[0].speed, 500);
    assert_int_equal(c.axis[1].speed, -1250);
    assert_int_equal(c.axis[2].speed, 0);
    assert_int_equal(c.axis[3].speed, 5000);
    assert_int_equal(c.axis[4].speed, -10000);
    assert_int_equal(c.axis[5].speed, 31416); /* 31415.9265 rounds up */
    assert_int_equal(c.axis[6].speed, -32767); /* -33000 saturates, never -32768 */

    uint8_t buf[PA10_LEN_C + 4];
    memset(buf, 0xAA, sizeof buf);
    assert_int_equal(pa10_encode_c(buf, PA10_LEN_C, &c), PA10_LEN_C);
    assert_memory_equal(buf, vec_c_cmd, PA10_LEN_C);
    for (size_t i = PA10_LEN_C; i < sizeof buf; i++)
        assert_int_equal(buf[i], 0xAA); /* nothing past cap */
}

static void test_c_command_hand_vector(void **state)
{
    (void)state;
    /* High and low bytes differ in every field; negative values; a trailer. */
    pa10_cmd_c_t c = {
        .seq = 0x7F,
        .axis = {
            {0x0006, 0x1234, -2},       /* -2 = 0xfffe */
            {0x0003, -4660, 0x0102},    /* -4660 = 65536 - 4660 = 60876 = 0xedcc */
            {0x0000, 0, 0},
            {0x0102, 32767, -32767},    /* 0x7fff, 0x8001 */
            {0xABCD, -1, 1},            /* 0xffff, 0x0001 */
            {0x0005, 255, -256},        /* 0x00ff, 0xff00 */
            {0x8001, -12345, 12345},    /* 65536 - 12345 = 53191 = 0xcfc7; 12345 = 0x3039 */
        },
        .trailer = 0xA55A,
    };
    static const uint8_t want[PA10_LEN_C] = {
        0x7f, 0x43,
        0x00, 0x06, 0x12, 0x34, 0xff, 0xfe,
        0x00, 0x03, 0xed, 0xcc, 0x01, 0x02,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
        0x01, 0x02, 0x7f, 0xff, 0x80, 0x01,
        0xab, 0xcd, 0xff, 0xff, 0x00, 0x01,
        0x00, 0x05, 0x00, 0xff, 0xff, 0x00,
        0x80, 0x01, 0xcf, 0xc7, 0x30, 0x39,
        0xa5, 0x5a,
    };
    uint8_t buf[64];
    assert_int_equal(pa10_encode_c(buf, sizeof buf, &c), PA10_LEN_C);
    assert_memory_equal(buf, want, PA10_LEN_C);

    pa10_cmd_t d;
    assert_int_equal(dec_cmd(want, sizeof want, &d), PA10_OK);
    assert_int_equal(d.seq, 0x7F);
    assert_int_equal(d.cmd, 'C');
    assert_int_equal(d.c.seq, 0x7F);
    assert_int_equal(d.c.axis[0].word, 0x0006);
    assert_int_equal(d.c.axis[0].torque, 0x1234);
    assert_int_equal(d.c.axis[0].speed, -2);
    assert_int_equal(d.c.axis[1].torque, -4660);
    assert_int_equal(d.c.axis[1].speed, 258);
    assert_int_equal(d.c.axis[3].word, 0x0102);
    assert_int_equal(d.c.axis[3].torque, 32767);
    assert_int_equal(d.c.axis[3].speed, -32767);
    assert_int_equal(d.c.axis[4].word, 0xABCD);
    assert_int_equal(d.c.axis[4].torque, -1);
    assert_int_equal(d.c.axis[5].speed, -256);
    assert_int_equal(d.c.axis[6].word, 0x8001);
    assert_int_equal(d.c.axis[6].torque, -12345);
    assert_int_equal(d.c.axis[6].speed, 12345);
    assert_int_equal(d.c.trailer, 0xA55A);
}

static void test_c_command_decode_vector(void **state)
{
    (void)state;
    pa10_cmd_t d;
    assert_int_equal(dec_cmd(vec_c_cmd, sizeof vec_c_cmd, &d), PA10_OK);
    assert_int_equal(d.seq, 5);
    assert_int_equal(d.cmd, PA10_CMD_CONTROL);
    assert_int_equal(d.axis, 0);
    static const int16_t want[PA10_AXES] = {500, -1250, 0, 5000, -10000, 31416, -32767};
    for (size_t i = 0; i < PA10_AXES; i++) {
        assert_int_equal(d.c.axis[i].word, 0x0002);
        assert_int_equal(d.c.axis[i].torque, 0);
        assert_int_equal(d.c.axis[i].speed, want[i]);
    }
    assert_int_equal(d.c.trailer, 0);
}

static void test_encode_c_errors(void **state)
{
    (void)state;
    pa10_cmd_c_t c;
    memset(&c, 0, sizeof c);
    uint8_t buf[PA10_LEN_C + 1];
    memset(buf, 0xAA, sizeof buf);
    assert_int_equal(pa10_encode_c(NULL, sizeof buf, &c), PA10_EINVAL);
    assert_int_equal(pa10_encode_c(buf, sizeof buf, NULL), PA10_EINVAL);
    c.seq = PA10_SEQ_MAX + 1;
    assert_int_equal(pa10_encode_c(buf, sizeof buf, &c), PA10_EINVAL);
    c.seq = 0xFF;
    assert_int_equal(pa10_encode_c(buf, sizeof buf, &c), PA10_EINVAL);
    c.seq = PA10_SEQ_MAX;
    assert_int_equal(pa10_encode_c(buf, PA10_LEN_C - 1, &c), PA10_ENOSPC);
    assert_int_equal(pa10_encode_c(buf, 0, &c), PA10_ENOSPC);
    for (size_t i = 0; i < sizeof buf; i++)
        assert_int_equal(buf[i], 0xAA);
    assert_int_equal(pa10_encode_c(buf, PA10_LEN_C, &c), PA10_LEN_C);
    assert_int_equal(buf[0], 0x7F);
    assert_int_equal(buf[PA10_LEN_C], 0xAA);
}

/* ---- short commands --------------------------------------------------- */

static void test_short_vectors(void **state)
{
    (void)state;
    uint8_t buf[8];
    static const uint8_t s[] = {0x06, 0x53}, e[] = {0x07, 0x45}, t[] = {0x08, 0x54};
    static const uint8_t a[] = {0x09, 0x41, 0x00, 0x03};

    assert_int_equal(pa10_encode_short(buf, 2, 6, 'S'), PA10_LEN_SHORT);
    assert_memory_equal(buf, s, 2);
    assert_int_equal(pa10_encode_short(buf, 2, 7, PA10_CMD_END), PA10_LEN_SHORT);
    assert_memory_equal(buf, e, 2);
    assert_int_equal(pa10_encode_short(buf, 2, 8, PA10_CMD_BRAKE_FREE), PA10_LEN_SHORT);
    assert_memory_equal(buf, t, 2);
    assert_int_equal(pa10_encode_a(buf, 4, 9, 3), PA10_LEN_A);
    assert_memory_equal(buf, a, 4);

    /* Axis number whose bytes differ: 0x0102 = 258. */
    static const uint8_t a2[] = {0x7f, 0x41, 0x01, 0x02};
    assert_int_equal(pa10_encode_a(buf, sizeof buf, 0x7F, 0x0102), PA10_LEN_A);
    assert_memory_equal(buf, a2, 4);

    pa10_cmd_t d;
    assert_int_equal(dec_cmd(s, 2, &d), PA10_OK);
    assert_int_equal(d.seq, 6);
    assert_int_equal(d.cmd, 'S');
    assert_int_equal(dec_cmd(e, 2, &d), PA10_OK);
    assert_int_equal(d.seq, 7);
    assert_int_equal(d.cmd, 'E');
    assert_int_equal(dec_cmd(t, 2, &d), PA10_OK);
    assert_int_equal(d.seq, 8);
    assert_int_equal(d.cmd, 'T');
    assert_int_equal(dec_cmd(a, 4, &d), PA10_OK);
    assert_int_equal(d.seq, 9);
    assert_int_equal(d.cmd, 'A');
    assert_int_equal(d.axis, 3);
    assert_int_equal(dec_cmd(a2, 4, &d), PA10_OK);
    assert_int_equal(d.axis, 258);

    /* The servo's replies to S/E/T echo the two bytes. */
    assert_int_equal(dec_short(s, 2, 6, 'S'), PA10_OK);
    assert_int_equal(dec_short(e, 2, 7, 'E'), PA10_OK);
    assert_int_equal(dec_short(t, 2, 8, 'T'), PA10_OK);
    assert_int_equal(dec_short(a, 2, 9, 'A'), PA10_OK);
    assert_int_equal(dec_short(a, 4, 9, 'A'), PA10_OK);
}

static void test_encode_short_errors(void **state)
{
    (void)state;
    uint8_t buf[4] = {0xAA, 0xAA, 0xAA, 0xAA};
    assert_int_equal(pa10_encode_short(NULL, 2, 0, 'S'), PA10_EINVAL);
    assert_int_equal(pa10_encode_short(buf, 2, 0x80, 'S'), PA10_EINVAL);
    assert_int_equal(pa10_encode_short(buf, 2, 0, 'C'), PA10_ECMD);
    assert_int_equal(pa10_encode_short(buf, 2, 0, 'A'), PA10_ECMD);
    assert_int_equal(pa10_encode_short(buf, 2, 0, 'X'), PA10_ECMD);
    assert_int_equal(pa10_encode_short(buf, 2, 0, 's'), PA10_ECMD);
    assert_int_equal(pa10_encode_short(buf, 2, 0, '\0'), PA10_ECMD);
    assert_int_equal(pa10_encode_short(buf, 1, 0, 'S'), PA10_ENOSPC);
    assert_int_equal(pa10_encode_short(buf, 0, 0, 'E'), PA10_ENOSPC);
    assert_int_equal(buf[0], 0xAA);
    assert_int_equal(pa10_encode_short(buf, 2, PA10_SEQ_MAX, 'S'), PA10_LEN_SHORT);
    assert_int_equal(buf[2], 0xAA);

    assert_int_equal(pa10_encode_a(NULL, 4, 0, 1), PA10_EINVAL);
    assert_int_equal(pa10_encode_a(buf, 4, 0x80, 1), PA10_EINVAL);
    assert_int_equal(pa10_encode_a(buf, 3, 0, 1), PA10_ENOSPC);
    assert_int_equal(pa10_encode_a(buf, 0, 0, 1), PA10_ENOSPC);
}

/* ---- C reply ---------------------------------------------------------- */

static void test_c_reply_vector(void **state)
{
    (void)state;
    pa10_reply_c_t r;
    assert_int_equal(dec_c_reply(vec_c_reply, sizeof vec_c_reply, 5, &r), PA10_OK);
    assert_int_equal(r.seq, 5);
    assert_false(r.has_inputs);
    assert_int_equal(r.din, 0);
    for (size_t k = 0; k < 4; k++)
        assert_int_equal(r.ain[k], 0);

    static const uint16_t st[PA10_AXES] = {0x0000, 0x0000, 0x8000, 0x0001, 0x00F0, 0x0000, 0x0002};
    static const int32_t ang[PA10_AXES] = {22756, -102400, 0, 204800, -274204, 375467, -580267};
    static const int16_t spd[PA10_AXES] = {500, -1250, 0, 5000, -10000, 0, 0};
    static const int16_t trq[PA10_AXES] = {100, -100, 0, 4096, -4096, 0, 1};
    static const double deg[PA10_AXES] = {10.0, -45.0, 0.0, 90.0, -120.5, 165.0, -255.0};
    for (size_t i = 0; i < PA10_AXES; i++) {
        assert_int_equal(r.axis[i].status, st[i]);
        assert_int_equal(r.axis[i].angle, ang[i]);
        assert_int_equal(r.axis[i].speed, spd[i]);
        assert_int_equal(r.axis[i].torque, trq[i]);
        /* The degrees of the table, to within half a count (360/819200/2 deg). */
        ASSERT_NEAR(pa10_counts_to_angle(r.axis[i].angle) * 180.0 / PI, deg[i],
                    360.0 / 819200.0 / 2.0);
        /* And the other way: degrees to the table's counts. */
        assert_int_equal(pa10_angle_to_counts(DEG(deg[i])), ang[i]);
    }
    assert_int_equal(r.cpu_status, 0x0001);

    /* What the status words mean. */
    const char *names[4];
    assert_int_equal(pa10_status_names(PA10_WORD_AXIS, r.axis[2].status, names, 4), 1);
    assert_string_equal(names[0], "servo power off");
    assert_int_equal(pa10_status_names(PA10_WORD_AXIS, r.axis[3].status, names, 4), 1);
    assert_string_equal(names[0], "positive limit");
    assert_int_equal(pa10_status_names(PA10_WORD_AXIS, r.axis[4].status, names, 4), 0);
    assert_int_equal(PA10_ALARM_CODE(r.axis[4].status), 0x0F);
    assert_string_equal(pa10_alarm_name(PA10_WORD_AXIS, PA10_ALARM_CODE(r.axis[4].status)),
                        "over-velocity");
    assert_int_equal(pa10_status_names(PA10_WORD_AXIS, r.axis[6].status, names, 4), 1);
    assert_string_equal(names[0], "negative limit");
    assert_int_equal(pa10_status_names(PA10_WORD_CPU, r.cpu_status, names, 4), 1);
    assert_string_equal(names[0], "dead-man switch closed");

    /* Encoding the decoded reply gives the same 74 bytes back. */
    uint8_t buf[PA10_LEN_C_REPLY_EXT];
    memset(buf, 0xAA, sizeof buf);
    assert_int_equal(pa10_encode_c_reply(buf, sizeof buf, &r), PA10_LEN_C_REPLY);
    assert_memory_equal(buf, vec_c_reply, PA10_LEN_C_REPLY);
    for (size_t i = PA10_LEN_C_REPLY; i < sizeof buf; i++)
        assert_int_equal(buf[i], 0xAA);
}

static void test_c_reply_ext_vector(void **state)
{
    (void)state;
    pa10_reply_c_t r;
    assert_int_equal(dec_c_reply(vec_c_reply_ext, sizeof vec_c_reply_ext, 0x7F, &r), PA10_OK);
    assert_int_equal(r.seq, 0x7F);
    assert_true(r.has_inputs);
    assert_int_equal(r.axis[0].status, 0x4003);
    assert_int_equal(r.axis[0].angle, INT32_MAX);
    assert_int_equal(r.axis[0].speed, 32767);
    assert_int_equal(r.axis[0].torque, -32767);
    assert_int_equal(r.axis[1].status, 0x8FF0);
    assert_int_equal(r.axis[1].angle, -2147483647);
    assert_int_equal(r.axis[1].speed, -32768);
    assert_int_equal(r.axis[1].torque, 258);
    assert_int_equal(r.axis[2].status, 0x0110);
    assert_int_equal(r.axis[2].angle, -1);
    assert_int_equal(r.axis[2].speed, -1);
    assert_int_equal(r.axis[2].torque, 1);
    assert_int_equal(r.axis[3].status, 0);
    assert_int_equal(r.axis[3].angle, 305419896);
    assert_int_equal(r.axis[3].speed, 4660);
    assert_int_equal(r.axis[3].torque, -4660);
    assert_int_equal(r.axis[4].status, 0x0130);
    assert_int_equal(r.axis[4].angle, -305419896);
    assert_int_equal(r.axis[4].speed, 256);
    assert_int_equal(r.axis[4].torque, -256);
    assert_int_equal(r.axis[5].status, 0x00A0);
    assert_int_equal(r.axis[5].angle, 819200);
    assert_int_equal(r.axis[5].speed, 5000);
    assert_int_equal(r.axis[5].torque, 4096);
    assert_int_equal(r.axis[6].status, 0x8000);
    assert_int_equal(r.axis[6].angle, INT32_MIN);
    assert_int_equal(r.axis[6].speed, 0);
    assert_int_equal(r.axis[6].torque, 0);
    assert_int_equal(r.cpu_status, 0x305D);
    assert_int_equal(r.din, 0x00A5);
    assert_int_equal(r.ain[0], 0x0000);
    assert_int_equal(r.ain[1], 0x0FFF);
    assert_int_equal(r.ain[2], 0x1234);
    assert_int_equal(r.ain[3], 0xFFFF);

    /* Meaning of the words: alarm codes 0xff, 0x11, 0x13, 0x0a; comm-CPU 0x05. */
    assert_string_equal(pa10_alarm_name(PA10_WORD_AXIS, PA10_ALARM_CODE(r.axis[1].status)),
                        "communication time-out");
    assert_string_equal(pa10_alarm_name(PA10_WORD_AXIS, PA10_ALARM_CODE(r.axis[2].status)),
                        "emergency-stop switch");
    assert_string_equal(pa10_alarm_name(PA10_WORD_AXIS, PA10_ALARM_CODE(r.axis[4].status)),
                        "limit switch");
    assert_string_equal(pa10_alarm_name(PA10_WORD_AXIS, PA10_ALARM_CODE(r.axis[5].status)),
                        "ipm");
    assert_string_equal(pa10_alarm_name(PA10_WORD_CPU, PA10_ALARM_CODE(r.cpu_status)),
                        "upper-controller communication time-out");
    const char *names[8];
    assert_int_equal(pa10_status_names(PA10_WORD_CPU, r.cpu_status, names, 8), 5);
    assert_string_equal(names[0], "dead-man switch closed");
    assert_string_equal(names[1], "100-volt output on");
    assert_string_equal(names[2], "emergency-stop switch open");
    assert_string_equal(names[3], "teaching switch closed");
    assert_string_equal(names[4], "limit switch open");

    uint8_t buf[PA10_LEN_C_REPLY_EXT + 2];
    memset(buf, 0xAA, sizeof buf);
    assert_int_equal(pa10_encode_c_reply(buf, PA10_LEN_C_REPLY_EXT, &r), PA10_LEN_C_REPLY_EXT);
    assert_memory_equal(buf, vec_c_reply_ext, PA10_LEN_C_REPLY_EXT);
    assert_int_equal(buf[PA10_LEN_C_REPLY_EXT], 0xAA);

    /* The first 74 bytes alone are the basic reply: same fields, no inputs. */
    pa10_reply_c_t b;
    assert_int_equal(dec_c_reply(vec_c_reply_ext, PA10_LEN_C_REPLY, 0x7F, &b), PA10_OK);
    assert_false(b.has_inputs);
    assert_int_equal(b.cpu_status, 0x305D);
    assert_int_equal(b.din, 0);
    assert_int_equal(b.axis[6].angle, INT32_MIN);
}

static void test_decode_c_reply_errors(void **state)
{
    (void)state;
    uint8_t big[300];
    memset(big, 0, sizeof big);
    memcpy(big, vec_c_reply_ext, sizeof vec_c_reply_ext); /* seq 0x7f, 'C' */
    pa10_reply_c_t r;

    assert_int_equal(pa10_decode_c_reply(NULL, 74, 5, &r), PA10_EINVAL);
    assert_int_equal(pa10_decode_c_reply(vec_c_reply, 74, 5, NULL), PA10_EINVAL);

    /* Too short: 0, 1, 2 (a short reply) .. 73. */
    for (size_t len = 0; len < PA10_LEN_C_REPLY; len++)
        assert_int_equal(dec_c_reply(big, len, 0x7F, &r), PA10_ESHORT);
    static const uint8_t s_reply[] = {0x05, 0x53};
    assert_int_equal(dec_c_reply(s_reply, 2, 5, &r), PA10_ESHORT);

    /* Wrong command character (checked before the long/length checks). */
    uint8_t wrong[PA10_LEN_C_REPLY];
    memcpy(wrong, vec_c_reply, sizeof wrong);
    wrong[1] = 'S';
    assert_int_equal(dec_c_reply(wrong, sizeof wrong, 5, &r), PA10_ECMD);
    wrong[1] = 'c';
    assert_int_equal(dec_c_reply(wrong, sizeof wrong, 5, &r), PA10_ECMD);
    big[1] = 'X';
    assert_int_equal(dec_c_reply(big, 85, 0x7F, &r), PA10_ECMD);
    big[1] = 'C';

    /* Too long: 85 .. 256. */
    for (size_t len = PA10_LEN_C_REPLY_EXT + 1; len <= 256; len++)
        assert_int_equal(dec_c_reply(big, len, 0x7F, &r), PA10_ELONG);

    /* Between the two forms: 75 .. 83, even with the wrong sequence number. */
    for (size_t len = PA10_LEN_C_REPLY + 1; len < PA10_LEN_C_REPLY_EXT; len++) {
        assert_int_equal(dec_c_reply(big, len, 0x7F, &r), PA10_ELENGTH);
        assert_int_equal(dec_c_reply(big, len, 0x00, &r), PA10_ELENGTH);
    }

    /* Sequence number not echoed, both forms. */
    assert_int_equal(dec_c_reply(vec_c_reply, 74, 4, &r), PA10_ESEQ);
    assert_int_equal(dec_c_reply(vec_c_reply, 74, 6, &r), PA10_ESEQ);
    assert_int_equal(dec_c_reply(vec_c_reply, 74, 0x85, &r), PA10_ESEQ);
    assert_int_equal(dec_c_reply(vec_c_reply_ext, 84, 0x00, &r), PA10_ESEQ);
    assert_int_equal(dec_c_reply(vec_c_reply_ext, 84, 0x7E, &r), PA10_ESEQ);
}

static void test_encode_c_reply_errors(void **state)
{
    (void)state;
    pa10_reply_c_t r;
    memset(&r, 0, sizeof r);
    uint8_t buf[PA10_LEN_C_REPLY_EXT];
    assert_int_equal(pa10_encode_c_reply(NULL, sizeof buf, &r), PA10_EINVAL);
    assert_int_equal(pa10_encode_c_reply(buf, sizeof buf, NULL), PA10_EINVAL);
    assert_int_equal(pa10_encode_c_reply(buf, PA10_LEN_C_REPLY - 1, &r), PA10_ENOSPC);
    assert_int_equal(pa10_encode_c_reply(buf, PA10_LEN_C_REPLY, &r), PA10_LEN_C_REPLY);
    r.has_inputs = true;
    assert_int_equal(pa10_encode_c_reply(buf, PA10_LEN_C_REPLY, &r), PA10_ENOSPC);
    assert_int_equal(pa10_encode_c_reply(buf, PA10_LEN_C_REPLY_EXT - 1, &r), PA10_ENOSPC);
    assert_int_equal(pa10_encode_c_reply(buf, PA10_LEN_C_REPLY_EXT, &r), PA10_LEN_C_REPLY_EXT);
    /* The servo echoes whatever sequence number it got, even above 0x7f. */
    r.seq = 0xC3;
    assert_int_equal(pa10_encode_c_reply(buf, sizeof buf, &r), PA10_LEN_C_REPLY_EXT);
    assert_int_equal(buf[0], 0xC3);
    assert_int_equal(buf[1], 'C');
}

/* ---- short replies ---------------------------------------------------- */

static void test_decode_short_reply_errors(void **state)
{
    (void)state;
    uint8_t buf[300];
    memset(buf, 0, sizeof buf);
    buf[0] = 0x11;
    buf[1] = 'S';

    assert_int_equal(pa10_decode_short_reply(NULL, 2, 0x11, 'S'), PA10_EINVAL);
    assert_int_equal(dec_short(buf, 2, 0x11, 'C'), PA10_EINVAL); /* C has its own decoder */
    assert_int_equal(dec_short(buf, 2, 0x11, 'X'), PA10_EINVAL);
    assert_int_equal(dec_short(buf, 2, 0x11, 's'), PA10_EINVAL);
    assert_int_equal(dec_short(buf, 0, 0x11, 'S'), PA10_ESHORT);
    assert_int_equal(dec_short(buf, 1, 0x11, 'S'), PA10_ESHORT);
    assert_int_equal(dec_short(buf, 1, 0x11, 'A'), PA10_ESHORT);
    assert_int_equal(dec_short(buf, 2, 0x11, 'E'), PA10_ECMD);
    assert_int_equal(dec_short(buf, 2, 0x11, 'T'), PA10_ECMD);
    assert_int_equal(dec_short(buf, 2, 0x11, 'A'), PA10_ECMD);
    assert_int_equal(dec_short(buf, 3, 0x11, 'S'), PA10_ELONG);
    assert_int_equal(dec_short(buf, 4, 0x11, 'S'), PA10_ELONG);
    assert_int_equal(dec_short(buf, 2, 0x12, 'S'), PA10_ESEQ);
    assert_int_equal(dec_short(buf, 2, 0x10, 'S'), PA10_ESEQ);
    assert_int_equal(dec_short(buf, 2, 0x11, 'S'), PA10_OK);

    /* A: 2 bytes or longer up to 253, extra bytes ignored. */
    buf[1] = 'A';
    assert_int_equal(dec_short(buf, 2, 0x11, 'A'), PA10_OK);
    assert_int_equal(dec_short(buf, 3, 0x11, 'A'), PA10_OK);
    assert_int_equal(dec_short(buf, 4, 0x11, 'A'), PA10_OK);
    assert_int_equal(dec_short(buf, PA10_LEN_MAX, 0x11, 'A'), PA10_OK);
    assert_int_equal(dec_short(buf, PA10_LEN_MAX + 1, 0x11, 'A'), PA10_ELONG);
    assert_int_equal(dec_short(buf, 256, 0x11, 'A'), PA10_ELONG);
    assert_int_equal(dec_short(buf, 4, 0x01, 'A'), PA10_ESEQ);
    assert_int_equal(dec_short(buf, 4, 0x11, 'S'), PA10_ECMD);
}

/* ---- host commands as the servo side sees them ------------------------ */

static void test_decode_cmd_errors(void **state)
{
    (void)state;
    uint8_t buf[300];
    memset(buf, 0, sizeof buf);
    pa10_cmd_t d;

    assert_int_equal(pa10_decode_cmd(NULL, 2, &d), PA10_EINVAL);
    buf[1] = 'S';
    assert_int_equal(pa10_decode_cmd(buf, 2, NULL), PA10_EINVAL);
    assert_int_equal(dec_cmd(buf, 0, &d), PA10_ESHORT);
    assert_int_equal(dec_cmd(buf, 1, &d), PA10_ESHORT);

    /* Unknown characters, including the ones libpa10 never sends. */
    static const char unknown[] = {'X', 'c', 's', 'M', 'W', 'P', 'R', '\0', (char)0xC3};
    for (size_t i = 0; i < sizeof unknown; i++) {
        buf[1] = (uint8_t)unknown[i];
        assert_int_equal(dec_cmd(buf, 2, &d), PA10_ECMD);
        assert_int_equal(dec_cmd(buf, 46, &d), PA10_ECMD);
    }

    /* Odd lengths: the data must be whole 16-bit words. */
    static const char all[] = {'S', 'E', 'T', 'A', 'C'};
    for (size_t i = 0; i < sizeof all; i++) {
        buf[1] = (uint8_t)all[i];
        for (size_t len = 3; len <= 255; len += 2)
            assert_int_equal(dec_cmd(buf, len, &d), PA10_ELENGTH);
    }

    /* Even but shorter than the command needs. */
    buf[1] = 'A';
    assert_int_equal(dec_cmd(buf, 2, &d), PA10_ESHORT);
    buf[1] = 'C';
    for (size_t len = 2; len < PA10_LEN_C; len += 2)
        assert_int_equal(dec_cmd(buf, len, &d), PA10_ESHORT);

    /* Even but longer than the command allows. */
    for (size_t i = 0; i < 3; i++) { /* S E T */
        buf[1] = (uint8_t)all[i];
        assert_int_equal(dec_cmd(buf, 4, &d), PA10_ELONG);
        assert_int_equal(dec_cmd(buf, 46, &d), PA10_ELONG);
    }
    buf[1] = 'A';
    assert_int_equal(dec_cmd(buf, 6, &d), PA10_ELONG);
    buf[1] = 'C';
    assert_int_equal(dec_cmd(buf, 48, &d), PA10_ELONG);
    assert_int_equal(dec_cmd(buf, 254, &d), PA10_ELONG);

    /* Sequence numbers above 0x7f are accepted and reported as sent. */
    buf[0] = 0xFF;
    buf[1] = 'E';
    assert_int_equal(dec_cmd(buf, 2, &d), PA10_OK);
    assert_int_equal(d.seq, 0xFF);
    assert_int_equal(d.cmd, 'E');
    buf[0] = 0x80;
    buf[1] = 'C';
    assert_int_equal(dec_cmd(buf, 46, &d), PA10_OK);
    assert_int_equal(d.seq, 0x80);
    assert_int_equal(d.c.seq, 0x80);
}

/* ---- ARCNET page ------------------------------------------------------ */

static void test_page_vector(void **state)
{
    (void)state;
    uint8_t page[PA10_PAGE_SIZE + 1];
    memset(page, 0xAA, sizeof page);
    assert_int_equal(pa10_page_encode(page, PA10_PAGE_SIZE, PA10_NODE_HOST, PA10_NODE_SERVO,
                                      vec_c_cmd, sizeof vec_c_cmd),
                     PA10_PAGE_SIZE);
    assert_int_equal(page[0], 0xFF);
    assert_int_equal(page[1], 0xFE);
    assert_int_equal(page[2], 0xD2); /* 256 - 46 = 210 = 0xd2 */
    for (size_t i = 3; i < 210; i++)
        assert_int_equal(page[i], 0);
    assert_memory_equal(page + 210, vec_c_cmd, 46); /* offsets 210..255 */
    assert_int_equal(page[PA10_PAGE_SIZE], 0xAA);    /* nothing past cap */

    uint8_t *copy = dup_exact(page, PA10_PAGE_SIZE);
    uint8_t sid = 0, did = 0;
    const uint8_t *pl = NULL;
    size_t n = 0;
    assert_int_equal(pa10_page_decode(copy, PA10_PAGE_SIZE, &sid, &did, &pl, &n), PA10_OK);
    assert_int_equal(sid, 0xFF);
    assert_int_equal(did, 0xFE);
    assert_int_equal(n, 46);
    assert_ptr_equal(pl, copy + 210);
    free(copy);
}

static void test_page_bounds(void **state)
{
    (void)state;
    uint8_t payload[PA10_LEN_MAX + 1];
    for (size_t i = 0; i < sizeof payload; i++)
        payload[i] = (uint8_t)(i + 1);
    uint8_t page[PA10_PAGE_SIZE];
    uint8_t sid, did;
    const uint8_t *pl;
    size_t n;

    /* Largest payload: 253 bytes, COUNT = 3, right after the header. */
    assert_int_equal(pa10_page_encode(page, sizeof page, 1, 2, payload, 253), PA10_PAGE_SIZE);
    assert_int_equal(page[2], 3);
    assert_memory_equal(page + 3, payload, 253);
    assert_int_equal(pa10_page_decode(page, sizeof page, &sid, &did, &pl, &n), PA10_OK);
    assert_int_equal(n, 253);
    assert_ptr_equal(pl, page + 3);
    assert_int_equal(sid, 1);
    assert_int_equal(did, 2);

    /* Smallest: 1 byte, COUNT = 255. */
    assert_int_equal(pa10_page_encode(page, sizeof page, 0xFE, 0xFF, payload, 1), PA10_PAGE_SIZE);
    assert_int_equal(page[2], 255);
    assert_int_equal(page[255], 1);
    assert_int_equal(pa10_page_decode(page, sizeof page, &sid, &did, &pl, &n), PA10_OK);
    assert_int_equal(n, 1);
    assert_ptr_equal(pl, page + 255);

    /* A 2-byte S at its place: COUNT 254 = 0xfe. */
    static const uint8_t s[] = {0x06, 0x53};
    assert_int_equal(pa10_page_encode(page, sizeof page, 0xFF, 0xFE, s, 2), PA10_PAGE_SIZE);
    assert_int_equal(page[2], 0xFE);
    assert_int_equal(page[254], 0x06);
    assert_int_equal(page[255], 0x53);

    /* The payload may already lie inside the page (in-place encoding). */
    memset(page, 0x55, sizeof page);
    memcpy(page, vec_c_cmd, sizeof vec_c_cmd);
    assert_int_equal(pa10_page_encode(page, sizeof page, 0xFF, 0xFE, page, sizeof vec_c_cmd),
                     PA10_PAGE_SIZE);
    assert_int_equal(page[2], 0xD2);
    assert_memory_equal(page + 210, vec_c_cmd, 46);
    for (size_t i = 3; i < 210; i++)
        assert_int_equal(page[i], 0);
}

static void test_page_errors(void **state)
{
    (void)state;
    uint8_t payload[PA10_LEN_MAX + 1];
    memset(payload, 0x11, sizeof payload);
    uint8_t page[PA10_PAGE_SIZE + 8];
    memset(page, 0, sizeof page);
    uint8_t sid, did;
    const uint8_t *pl;
    size_t n;

    assert_int_equal(pa10_page_encode(NULL, 256, 0, 0, payload, 2), PA10_EINVAL);
    assert_int_equal(pa10_page_encode(page, 256, 0, 0, NULL, 2), PA10_EINVAL);
    assert_int_equal(pa10_page_encode(page, 256, 0, 0, payload, 0), PA10_ELENGTH);
    assert_int_equal(pa10_page_encode(page, 256, 0, 0, payload, PA10_LEN_MAX + 1),
                     PA10_ELENGTH);
    assert_int_equal(pa10_page_encode(page, 255, 0, 0, payload, 2), PA10_ENOSPC);
    assert_int_equal(pa10_page_encode(page, 0, 0, 0, payload, 2), PA10_ENOSPC);

    page[2] = 0xFE;
    assert_int_equal(pa10_page_decode(NULL, 256, &sid, &did, &pl, &n), PA10_EINVAL);
    assert_int_equal(pa10_page_decode(page, 256, NULL, &did, &pl, &n), PA10_EINVAL);
    assert_int_equal(pa10_page_decode(page, 256, &sid, NULL, &pl, &n), PA10_EINVAL);
    assert_int_equal(pa10_page_decode(page, 256, &sid, &did, NULL, &n), PA10_EINVAL);
    assert_int_equal(pa10_page_decode(page, 256, &sid, &did, &pl, NULL), PA10_EINVAL);
    assert_int_equal(pa10_page_decode(page, 0, &sid, &did, &pl, &n), PA10_ESHORT);
    assert_int_equal(pa10_page_decode(page, 3, &sid, &did, &pl, &n), PA10_ESHORT);
    assert_int_equal(pa10_page_decode(page, 255, &sid, &did, &pl, &n), PA10_ESHORT);
    assert_int_equal(pa10_page_decode(page, 257, &sid, &did, &pl, &n), PA10_ELONG);
    assert_int_equal(pa10_page_decode(page, sizeof page, &sid, &did, &pl, &n), PA10_ELONG);

    /* COUNT 0, 1, 2 would put the payload over the header (0 marks a long packet). */
    for (unsigned c = 0; c < 3; c++) {
        page[2] = (uint8_t)c;
        uint8_t *copy = dup_exact(page, PA10_PAGE_SIZE);
        assert_int_equal(pa10_page_decode(copy, PA10_PAGE_SIZE, &sid, &did, &pl, &n),
                         PA10_ECOUNT);
        free(copy);
    }
    /* Every COUNT from 3 to 255 is a valid short packet of 256 - COUNT bytes. */
    for (unsigned c = 3; c < 256; c++) {
        page[2] = (uint8_t)c;
        assert_int_equal(pa10_page_decode(page, PA10_PAGE_SIZE, &sid, &did, &pl, &n), PA10_OK);
        assert_int_equal(n, 256 - c);
        assert_ptr_equal(pl, page + c);
    }
}

/* ---- units ------------------------------------------------------------ */

static void test_speed_units(void **state)
{
    (void)state;
    /* 2*pi rad/s = 31415.93 counts: the codec rounds to 31416 (the limit checker,
     * not the codec, keeps the command at the axis maximum). */
    assert_int_equal(pa10_speed_to_counts(2.0 * PI), 31416);
    assert_int_equal(pa10_speed_to_counts(-2.0 * PI), -31416);

    /* Granularity 0.0002 rad/s = 1 count. */
    assert_int_equal(pa10_speed_to_counts(0.0002), 1);
    assert_int_equal(pa10_speed_to_counts(-0.0002), -1);
    assert_int_equal(pa10_speed_to_counts(0.00009), 0);  /* 0.45 */
    assert_int_equal(pa10_speed_to_counts(0.00029), 1);  /* 1.45 */
    assert_int_equal(pa10_speed_to_counts(0.00031), 2);  /* 1.55 */
    assert_int_equal(pa10_speed_to_counts(-0.00031), -2);
    assert_int_equal(pa10_speed_to_counts(0.0), 0);
    assert_int_equal(pa10_speed_to_counts(-0.0), 0);
    ASSERT_NEAR(pa10_counts_to_speed(1), 0.0002, 1e-15);
    ASSERT_NEAR(pa10_counts_to_speed(-1), -0.0002, 1e-15);
    ASSERT_NEAR(pa10_counts_to_speed(5000), 1.0, 1e-15);
    ASSERT_NEAR(pa10_counts_to_speed(32767), 6.5534, 1e-12);
    ASSERT_NEAR(pa10_counts_to_speed(-32767), -6.5534, 1e-12);
    ASSERT_NEAR(pa10_counts_to_speed(-32768), -6.5536, 1e-12);

    /* Ties go away from zero: 1/16 rad/s * 5000 = 312.5 exactly, 3/16 -> 937.5. */
    assert_int_equal(pa10_speed_to_counts(0.0625), 313);
    assert_int_equal(pa10_speed_to_counts(-0.0625), -313);
    assert_int_equal(pa10_speed_to_counts(0.1875), 938);
    assert_int_equal(pa10_speed_to_counts(-0.1875), -938);

    /* Symmetric saturation at +-32767, never -32768. */
    assert_int_equal(pa10_speed_to_counts(6.5532), 32766);   /* 32766.0 */
    assert_int_equal(pa10_speed_to_counts(6.5534), 32767);   /* 32767.0 */
    assert_int_equal(pa10_speed_to_counts(6.5535), 32767);   /* 32767.5 would round to 32768 */
    assert_int_equal(pa10_speed_to_counts(6.6), 32767);
    assert_int_equal(pa10_speed_to_counts(1e300), 32767);
    assert_int_equal(pa10_speed_to_counts(INFINITY), 32767);
    assert_int_equal(pa10_speed_to_counts(-6.5532), -32766);
    assert_int_equal(pa10_speed_to_counts(-6.5534), -32767);
    assert_int_equal(pa10_speed_to_counts(-6.5536), -32767); /* -32768.0 */
    assert_int_equal(pa10_speed_to_counts(-6.6), -32767);
    assert_int_equal(pa10_speed_to_counts(-1e300), -32767);
    assert_int_equal(pa10_speed_to_counts(-INFINITY), -32767);
    assert_int_equal(pa10_speed_to_counts(NAN), 0);

    /* Every count survives counts -> rad/s -> counts. */
    for (int32_t c = -32767; c <= 32767; c++)
        assert_int_equal(pa10_speed_to_counts(pa10_counts_to_speed((int16_t)c)), c);
}

static void test_angle_units(void **state)
{
    (void)state;
    /* 819200 counts per revolution. */
    assert_int_equal(pa10_angle_to_counts(2.0 * PI), 819200);
    assert_int_equal(pa10_angle_to_counts(PI), 409600);
    assert_int_equal(pa10_angle_to_counts(-PI / 2.0), -204800);
    assert_int_equal(pa10_angle_to_counts(0.0), 0);
    ASSERT_NEAR(pa10_counts_to_angle(819200), 2.0 * PI, 1e-12);
    ASSERT_NEAR(pa10_counts_to_angle(-409600), -PI, 1e-12);
    ASSERT_NEAR(pa10_counts_to_angle(1), 2.0 * PI / 819200.0, 1e-18);

    /* Rounding: 1 count = 7.67e-6 rad; 0.4 and 0.6 counts. */
    double one = 2.0 * PI / 819200.0;
    assert_int_equal(pa10_angle_to_counts(0.4 * one), 0);
    assert_int_equal(pa10_angle_to_counts(0.6 * one), 1);
    assert_int_equal(pa10_angle_to_counts(-0.6 * one), -1);
    assert_int_equal(pa10_angle_to_counts(100.4 * one), 100);
    assert_int_equal(pa10_angle_to_counts(-100.6 * one), -101);

    /* INT32 extremes: 2147483647 counts = 2621.44 revolutions. */
    assert_int_equal(pa10_angle_to_counts(pa10_counts_to_angle(INT32_MAX)), INT32_MAX);
    assert_int_equal(pa10_angle_to_counts(pa10_counts_to_angle(INT32_MAX - 1)), INT32_MAX - 1);
    assert_int_equal(pa10_angle_to_counts(pa10_counts_to_angle(-INT32_MAX)), -INT32_MAX);
    assert_int_equal(pa10_angle_to_counts(pa10_counts_to_angle(-INT32_MAX + 1)), -INT32_MAX + 1);
    /* Beyond: saturate to INT32_MIN+1 .. INT32_MAX. */
    assert_int_equal(pa10_angle_to_counts(pa10_counts_to_angle(INT32_MIN)), INT32_MIN + 1);
    assert_int_equal(pa10_angle_to_counts(3000.0 * 2.0 * PI), INT32_MAX);
    assert_int_equal(pa10_angle_to_counts(-3000.0 * 2.0 * PI), INT32_MIN + 1);
    assert_int_equal(pa10_angle_to_counts(1e300), INT32_MAX);
    assert_int_equal(pa10_angle_to_counts(-1e300), INT32_MIN + 1);
    assert_int_equal(pa10_angle_to_counts(INFINITY), INT32_MAX);
    assert_int_equal(pa10_angle_to_counts(-INFINITY), INT32_MIN + 1);
    assert_int_equal(pa10_angle_to_counts(NAN), 0);

    /* Counts -> rad -> counts on a spread of values. */
    uint32_t s = 0x12345678u;
    for (int i = 0; i < 20000; i++) {
        int32_t c = (int32_t)(rng_next(&s) & 0x7FFFFFFFu) - (int32_t)0x40000000;
        assert_int_equal(pa10_angle_to_counts(pa10_counts_to_angle(c)), c);
    }
}

static void test_torque_units(void **state)
{
    (void)state;
    /* 4096 counts = rated torque. S1 4.64 N.m, E1 2.0, W2 0.29. */
    assert_int_equal(pa10_torque_to_counts(4.64, 4.64), 4096);
    assert_int_equal(pa10_torque_to_counts(-4.64, 4.64), -4096);
    assert_int_equal(pa10_torque_to_counts(1.0, 2.0), 2048);
    assert_int_equal(pa10_torque_to_counts(-0.145, 0.29), -2048);
    assert_int_equal(pa10_torque_to_counts(0.001, 2.0), 2);   /* 2.048 */
    assert_int_equal(pa10_torque_to_counts(0.0013, 2.0), 3);  /* 2.6624 */
    ASSERT_NEAR(pa10_counts_to_torque(4096, 4.64), 4.64, 1e-12);
    ASSERT_NEAR(pa10_counts_to_torque(-2048, 2.0), -1.0, 1e-12);
    ASSERT_NEAR(pa10_counts_to_torque(1, 0.29), 0.29 / 4096.0, 1e-15);

    /* Ties away from zero, rated 1 N.m: 2^-13 N.m = 0.5 counts exactly. */
    double half = 1.0 / 8192.0;
    assert_int_equal(pa10_torque_to_counts(half, 1.0), 1);
    assert_int_equal(pa10_torque_to_counts(-half, 1.0), -1);
    assert_int_equal(pa10_torque_to_counts(3.0 * half, 1.0), 2);   /* 1.5 */
    assert_int_equal(pa10_torque_to_counts(5.0 * half, 1.0), 3);   /* 2.5: not 2 (no banker's) */
    assert_int_equal(pa10_torque_to_counts(-5.0 * half, 1.0), -3);
    /* Rated 4096 N.m makes counts equal N.m: the largest double below 0.5
     * must give 0 (floor(x + 0.5) would give 1). */
    assert_int_equal(pa10_torque_to_counts(0.49999999999999994, 4096.0), 0);
    assert_int_equal(pa10_torque_to_counts(-0.49999999999999994, 4096.0), 0);
    assert_int_equal(pa10_torque_to_counts(32766.5, 4096.0), 32767);
    assert_int_equal(pa10_torque_to_counts(-32766.5, 4096.0), -32767);

    /* Saturation both ends. */
    assert_int_equal(pa10_torque_to_counts(100.0, 0.29), 32767);
    assert_int_equal(pa10_torque_to_counts(-100.0, 0.29), -32767);
    assert_int_equal(pa10_torque_to_counts(-32768.0, 4096.0), -32767);
    assert_int_equal(pa10_torque_to_counts(INFINITY, 2.0), 32767);
    assert_int_equal(pa10_torque_to_counts(-INFINITY, 2.0), -32767);

    /* NaN or a rated torque <= 0 gives 0. */
    assert_int_equal(pa10_torque_to_counts(NAN, 2.0), 0);
    assert_int_equal(pa10_torque_to_counts(1.0, NAN), 0);
    assert_int_equal(pa10_torque_to_counts(1.0, 0.0), 0);
    assert_int_equal(pa10_torque_to_counts(1.0, -2.0), 0);
    assert_int_equal(pa10_torque_to_counts(1.0, -INFINITY), 0);
}

/* ---- names ------------------------------------------------------------ */

struct named {
    unsigned value;
    const char *name;
};

static const struct named axis_bits[] = {
    {0x0001, "positive limit"},
    {0x0002, "negative limit"},
    {0x4000, "servo uncontrollable"},
    {0x8000, "servo power off"},
};

static const struct named cpu_bits[] = {
    {0x0001, "dead-man switch closed"},
    {0x0002, "power-supply temperature"},
    {0x0004, "100-volt output on"},
    {0x0008, "emergency-stop switch open"},
    {0x1000, "teaching switch closed"},
    {0x2000, "limit switch open"},
    {0x4000, "uncontrollable"},
};

static const struct named axis_alarms[] = {
    {0x00, "none"},
    {0x01, "shared memory"},
    {0x02, "eeprom"},
    {0x05, "cpu"},
    {0x06, "velocity deviation"},
    {0x07, "resolver deviation"},
    {0x08, "position limit exceeded"},
    {0x09, "motor torque"},
    {0x0A, "ipm"},
    {0x0B, "brake short circuit"},
    {0x0C, "motor-side resolver short"},
    {0x0D, "gear-side resolver short"},
    {0x0E, "over-current"},
    {0x0F, "over-velocity"},
    {0x10, "unknown cpu anomaly"},
    {0x11, "emergency-stop switch"},
    {0x12, "dead-man switch off"},
    {0x13, "limit switch"},
    {0xFF, "communication time-out"},
};

static const struct named cpu_alarms[] = {
    {0x00, "none"},
    {0x02, "eeprom"},
    {0x03, "arcnet initialisation"},
    {0x04, "cpu"},
    {0x05, "upper-controller communication time-out"},
    {0x06, "power temperature"},
    {0x07, "100-volt output"},
    {0x10, "unknown anomaly"},
    {0x11, "emergency stop"},
    {0x12, "dead-man switch"},
    {0x13, "limit switch"},
};

static bool in_list(const struct named *l, size_t n, unsigned v)
{
    for (size_t i = 0; i < n; i++)
        if (l[i].value == v)
            return true;
    return false;
}

static void check_lowercase(const char *s)
{
    assert_non_null(s);
    assert_true(strlen(s) > 0);
    for (const char *p = s; *p; p++)
        assert_false(*p >= 'A' && *p <= 'Z');
}

static void test_alarm_names(void **state)
{
    (void)state;
    for (size_t i = 0; i < ARRAY_LEN(axis_alarms); i++) {
        const char *n = pa10_alarm_name(PA10_WORD_AXIS, axis_alarms[i].value);
        assert_non_null(n);
        assert_string_equal(n, axis_alarms[i].name);
        check_lowercase(n);
    }
    for (size_t i = 0; i < ARRAY_LEN(cpu_alarms); i++) {
        const char *n = pa10_alarm_name(PA10_WORD_CPU, cpu_alarms[i].value);
        assert_non_null(n);
        assert_string_equal(n, cpu_alarms[i].name);
        check_lowercase(n);
    }
    /* The header's macros name the same codes. */
    assert_string_equal(pa10_alarm_name(PA10_WORD_AXIS, PA10_ALARM_OVER_VELOCITY), "over-velocity");
    assert_string_equal(pa10_alarm_name(PA10_WORD_AXIS, PA10_ALARM_COMM_TIMEOUT),
                        "communication time-out");
    assert_string_equal(pa10_alarm_name(PA10_WORD_CPU, PA10_CPU_ALARM_HOST_TIMEOUT),
                        "upper-controller communication time-out");

    /* Every other code of the 8-bit field is unknown: NULL. */
    for (unsigned c = 0; c < 0x100; c++) {
        if (!in_list(axis_alarms, ARRAY_LEN(axis_alarms), c))
            assert_null(pa10_alarm_name(PA10_WORD_AXIS, c));
        if (!in_list(cpu_alarms, ARRAY_LEN(cpu_alarms), c))
            assert_null(pa10_alarm_name(PA10_WORD_CPU, c));
    }
    /* Codes that are only known to the other kind. */
    assert_null(pa10_alarm_name(PA10_WORD_CPU, 0x01));
    assert_null(pa10_alarm_name(PA10_WORD_CPU, 0xFF));
    assert_null(pa10_alarm_name(PA10_WORD_AXIS, 0x03));
    assert_null(pa10_alarm_name(PA10_WORD_AXIS, 0x04));
    /* Out of the 8-bit range, or a flag bit's value that is not a code. */
    assert_null(pa10_alarm_name(PA10_WORD_AXIS, 0x100));
    assert_null(pa10_alarm_name(PA10_WORD_AXIS, 0x101));
    assert_null(pa10_alarm_name(PA10_WORD_AXIS, 0x8000));
    assert_null(pa10_alarm_name(PA10_WORD_CPU, 0x1000));
    /* Unknown kind. */
    assert_null(pa10_alarm_name((pa10_word_kind_t)2, 0x01));
    assert_null(pa10_alarm_name((pa10_word_kind_t)2, 0x00));
}

static void check_bits(pa10_word_kind_t kind, const struct named *bits, size_t nbits)
{
    const char *names[16];
    for (unsigned b = 0; b < 16; b++) {
        uint16_t w = (uint16_t)(1u << b);
        size_t k = pa10_status_names(kind, w, names, 16);
        if (b >= 4 && b <= 11) {
            assert_int_equal(k, 0); /* alarm code field, not flags */
            continue;
        }
        bool named = false;
        for (size_t i = 0; i < nbits; i++) {
            if (bits[i].value == w) {
                named = true;
                assert_int_equal(k, 1);
                assert_string_equal(names[0], bits[i].name);
                check_lowercase(names[0]);
            }
        }
        if (!named)
            assert_int_equal(k, 0); /* unnamed bits are skipped */
    }
    /* All of them at once, in bit order (the lists above are in bit order). */
    uint16_t all = 0;
    for (size_t i = 0; i < nbits; i++)
        all = (uint16_t)(all | bits[i].value);
    assert_int_equal(pa10_status_names(kind, 0xFFFF, names, 16), nbits);
    assert_int_equal(pa10_status_names(kind, all, names, 16), nbits);
    for (size_t i = 0; i < nbits; i++)
        assert_string_equal(names[i], bits[i].name);
}

static void test_status_names(void **state)
{
    (void)state;
    check_bits(PA10_WORD_AXIS, axis_bits, ARRAY_LEN(axis_bits));
    check_bits(PA10_WORD_CPU, cpu_bits, ARRAY_LEN(cpu_bits));

    const char *names[4];
    assert_int_equal(pa10_status_names(PA10_WORD_AXIS, 0x0000, names, 4), 0);
    assert_int_equal(pa10_status_names(PA10_WORD_AXIS, 0x0FF0, names, 4), 0);
    assert_int_equal(pa10_status_names(PA10_WORD_AXIS, 0x3008, names, 4), 0); /* unnamed */
    assert_int_equal(pa10_status_names(PA10_WORD_CPU, 0x8000, names, 4), 0);
    assert_int_equal(pa10_status_names((pa10_word_kind_t)2, 0xFFFF, names, 4), 0);

    /* cap smaller than the count: 0xc003 has 4 named bits; only 2 are written. */
    const char *few[4] = {NULL, NULL, NULL, NULL};
    const char *sentinel = "untouched";
    few[2] = sentinel;
    few[3] = sentinel;
    assert_int_equal(pa10_status_names(PA10_WORD_AXIS, 0xC003, few, 2), 4);
    assert_string_equal(few[0], "positive limit");
    assert_string_equal(few[1], "negative limit");
    assert_ptr_equal(few[2], sentinel);
    assert_ptr_equal(few[3], sentinel);
    /* cap 0 (names may then be NULL): just the count. */
    assert_int_equal(pa10_status_names(PA10_WORD_AXIS, 0xC003, NULL, 0), 4);
    assert_int_equal(pa10_status_names(PA10_WORD_CPU, 0x7009, NULL, 0), 5);
    few[0] = sentinel;
    assert_int_equal(pa10_status_names(PA10_WORD_CPU, 0x0009, few, 0), 2);
    assert_ptr_equal(few[0], sentinel);
    /* cap 1: the lowest bit only. */
    assert_int_equal(pa10_status_names(PA10_WORD_CPU, 0x6008, few, 1), 3);
    assert_string_equal(few[0], "emergency-stop switch open");
}

/* ---- round trips ------------------------------------------------------ */

static void test_round_trip_reply(void **state)
{
    (void)state;
    uint32_t s = 0xC0FFEEu;
    for (int it = 0; it < 5000; it++) {
        pa10_reply_c_t r, d;
        memset(&r, 0, sizeof r);
        r.seq = (uint8_t)(rng_next(&s) & 0x7F);
        for (size_t i = 0; i < PA10_AXES; i++) {
            r.axis[i].status = (uint16_t)rng_next(&s);
            r.axis[i].angle = (int32_t)(rng_next(&s) & 0x7FFFFFFFu) * ((it & 1) ? -1 : 1);
            r.axis[i].speed = (int16_t)((int32_t)(rng_next(&s) & 0xFFFFu) - 32768);
            r.axis[i].torque = (int16_t)((int32_t)(rng_next(&s) & 0xFFFFu) - 32768);
        }
        r.cpu_status = (uint16_t)rng_next(&s);
        r.has_inputs = (it % 3) == 0;
        if (r.has_inputs) {
            r.din = (uint16_t)rng_next(&s);
            for (size_t k = 0; k < 4; k++)
                r.ain[k] = (uint16_t)rng_next(&s);
        }
        uint8_t buf[PA10_LEN_C_REPLY_EXT];
        int n = pa10_encode_c_reply(buf, sizeof buf, &r);
        assert_int_equal(n, r.has_inputs ? 84 : 74);
        assert_int_equal(buf[0], r.seq);
        assert_int_equal(buf[1], 'C');
        /* Spot check of the big-endian layout: axis 3 angle at 4 + 30. */
        assert_int_equal(buf[34], (uint8_t)((uint32_t)r.axis[3].angle >> 24));
        assert_int_equal(buf[37], (uint8_t)((uint32_t)r.axis[3].angle & 0xFF));
        assert_int_equal(dec_c_reply(buf, (size_t)n, r.seq, &d), PA10_OK);
        assert_int_equal(d.seq, r.seq);
        for (size_t i = 0; i < PA10_AXES; i++) {
            assert_int_equal(d.axis[i].status, r.axis[i].status);
            assert_int_equal(d.axis[i].angle, r.axis[i].angle);
            assert_int_equal(d.axis[i].speed, r.axis[i].speed);
            assert_int_equal(d.axis[i].torque, r.axis[i].torque);
        }
        assert_int_equal(d.cpu_status, r.cpu_status);
        assert_int_equal(d.has_inputs, r.has_inputs);
        assert_int_equal(d.din, r.din);
        for (size_t k = 0; k < 4; k++)
            assert_int_equal(d.ain[k], r.ain[k]);
        /* The wrong sequence number is refused. */
        assert_int_equal(dec_c_reply(buf, (size_t)n, (uint8_t)((r.seq + 1) & 0x7F), &d),
                         PA10_ESEQ);
    }
}

static void test_round_trip_cmd(void **state)
{
    (void)state;
    uint32_t s = 0xBADC0DEu;
    for (int it = 0; it < 5000; it++) {
        pa10_cmd_c_t c;
        memset(&c, 0, sizeof c);
        c.seq = (uint8_t)(it % (PA10_SEQ_MAX + 1)); /* every seq, wrapping */
        for (size_t i = 0; i < PA10_AXES; i++) {
            c.axis[i].word = (uint16_t)rng_next(&s);
            c.axis[i].torque = (int16_t)((int32_t)(rng_next(&s) & 0xFFFFu) - 32768);
            c.axis[i].speed = pa10_speed_to_counts(((double)rng_next(&s) / 4294967295.0 - 0.5) * 16.0);
            assert_true(c.axis[i].speed >= -32767 && c.axis[i].speed <= 32767);
        }
        c.trailer = (uint16_t)rng_next(&s);
        uint8_t buf[PA10_LEN_C];
        assert_int_equal(pa10_encode_c(buf, sizeof buf, &c), PA10_LEN_C);
        pa10_cmd_t d;
        assert_int_equal(dec_cmd(buf, sizeof buf, &d), PA10_OK);
        assert_int_equal(d.seq, c.seq);
        assert_int_equal(d.cmd, 'C');
        assert_int_equal(d.c.seq, c.seq);
        for (size_t i = 0; i < PA10_AXES; i++) {
            assert_int_equal(d.c.axis[i].word, c.axis[i].word);
            assert_int_equal(d.c.axis[i].torque, c.axis[i].torque);
            assert_int_equal(d.c.axis[i].speed, c.axis[i].speed);
        }
        assert_int_equal(d.c.trailer, c.trailer);

        /* The same through an ARCNET page. */
        uint8_t page[PA10_PAGE_SIZE];
        assert_int_equal(pa10_page_encode(page, sizeof page, PA10_NODE_HOST, PA10_NODE_SERVO,
                                          buf, sizeof buf),
                         PA10_PAGE_SIZE);
        uint8_t sid, did;
        const uint8_t *pl;
        size_t n;
        assert_int_equal(pa10_page_decode(page, sizeof page, &sid, &did, &pl, &n), PA10_OK);
        assert_int_equal(n, PA10_LEN_C);
        assert_memory_equal(pl, buf, PA10_LEN_C);
    }

    /* Short commands and A for every sequence number. */
    static const char sh[] = {'S', 'E', 'T'};
    for (unsigned seq = 0; seq <= PA10_SEQ_MAX; seq++) {
        uint8_t buf[4];
        pa10_cmd_t d;
        for (size_t k = 0; k < sizeof sh; k++) {
            assert_int_equal(pa10_encode_short(buf, sizeof buf, (uint8_t)seq, sh[k]), 2);
            assert_int_equal(dec_cmd(buf, 2, &d), PA10_OK);
            assert_int_equal(d.seq, seq);
            assert_int_equal(d.cmd, sh[k]);
            assert_int_equal(dec_short(buf, 2, (uint8_t)seq, sh[k]), PA10_OK);
        }
        uint16_t axis = (uint16_t)(seq * 517u);
        assert_int_equal(pa10_encode_a(buf, sizeof buf, (uint8_t)seq, axis), 4);
        assert_int_equal(dec_cmd(buf, 4, &d), PA10_OK);
        assert_int_equal(d.seq, seq);
        assert_int_equal(d.cmd, 'A');
        assert_int_equal(d.axis, axis);
    }
}

/* ---- error strings ---------------------------------------------------- */

static void test_error_strings(void **state)
{
    (void)state;
    const char *texts[32];
    const char *names[32];
    size_t n = 0;
    for (int e = PA10_OK; e >= PA10_EABI; e--) {
        const char *t = pa10_strerror(e);
        const char *m = pa10_errname(e);
        assert_non_null(t);
        assert_non_null(m);
        assert_string_not_equal(t, "unknown error");
        assert_string_not_equal(m, "PA10_E?");
        assert_true(strncmp(m, "PA10_", 5) == 0);
        for (size_t i = 0; i < n; i++) {
            assert_string_not_equal(t, texts[i]);
            assert_string_not_equal(m, names[i]);
        }
        texts[n] = t;
        names[n] = m;
        n++;
    }
    assert_int_equal(n, 26);
    assert_string_equal(pa10_errname(PA10_ESEQ), "PA10_ESEQ");
    assert_string_equal(pa10_errname(PA10_ELENGTH), "PA10_ELENGTH");
    assert_string_equal(pa10_strerror(1), "unknown error");
    assert_string_equal(pa10_strerror(PA10_EABI - 1), "unknown error");
    assert_string_equal(pa10_errname(PA10_EABI - 1), "PA10_E?");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_c_command_vector),
        cmocka_unit_test(test_c_command_hand_vector),
        cmocka_unit_test(test_c_command_decode_vector),
        cmocka_unit_test(test_encode_c_errors),
        cmocka_unit_test(test_short_vectors),
        cmocka_unit_test(test_encode_short_errors),
        cmocka_unit_test(test_c_reply_vector),
        cmocka_unit_test(test_c_reply_ext_vector),
        cmocka_unit_test(test_decode_c_reply_errors),
        cmocka_unit_test(test_encode_c_reply_errors),
        cmocka_unit_test(test_decode_short_reply_errors),
        cmocka_unit_test(test_decode_cmd_errors),
        cmocka_unit_test(test_page_vector),
        cmocka_unit_test(test_page_bounds),
        cmocka_unit_test(test_page_errors),
        cmocka_unit_test(test_speed_units),
        cmocka_unit_test(test_angle_units),
        cmocka_unit_test(test_torque_units),
        cmocka_unit_test(test_alarm_names),
        cmocka_unit_test(test_status_names),
        cmocka_unit_test(test_round_trip_reply),
        cmocka_unit_test(test_round_trip_cmd),
        cmocka_unit_test(test_error_strings),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

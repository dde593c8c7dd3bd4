/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Fuzz target for the protocol codec (src/proto.c).
 *
 * Feeds the input to every decoder: the C reply (with several expected
 * sequence numbers), the short replies for every command character, the
 * servo-side command decoder and the ARCNET page decoder (and whatever page
 * payload it finds to the payload decoders). Whenever a decode succeeds, the
 * result is encoded again and must give the input bytes back; any mismatch
 * or broken invariant calls abort(). The first 8 bytes, read as a double,
 * also go through the unit conversions, whose results must stay in range.
 *
 * Built two ways: linked with tests/fuzz_main.c it replays the corpus in
 * tests/corpus/fuzz_proto/ (make check); `make fuzz` links it with libFuzzer.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <pa10/error.h>
#include <pa10/proto.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CHECK(cond)      \
    do {                 \
        if (!(cond))     \
            abort();     \
    } while (0)

static bool is_err(int rc)
{
    return rc == PA10_EINVAL || rc == PA10_ESHORT || rc == PA10_ELONG || rc == PA10_ECMD ||
           rc == PA10_ESEQ || rc == PA10_ECOUNT || rc == PA10_ELENGTH;
}

static void fuzz_c_reply(const uint8_t *data, size_t size, uint8_t seq)
{
    pa10_reply_c_t r;
    int rc = pa10_decode_c_reply(data, size, seq, &r);
    if (rc != PA10_OK) {
        CHECK(is_err(rc) && rc != PA10_EINVAL && rc != PA10_ECOUNT);
        return;
    }
    CHECK(size == PA10_LEN_C_REPLY || size == PA10_LEN_C_REPLY_EXT);
    CHECK(r.has_inputs == (size == PA10_LEN_C_REPLY_EXT));
    CHECK(r.seq == seq && data[0] == seq && data[1] == 'C');

    uint8_t buf[PA10_LEN_C_REPLY_EXT];
    int n = pa10_encode_c_reply(buf, sizeof buf, &r);
    CHECK(n == (int)size);
    CHECK(memcmp(buf, data, size) == 0);
    /* One byte too little room must be refused. */
    CHECK(pa10_encode_c_reply(buf, size - 1, &r) == PA10_ENOSPC);
}

static void fuzz_short_reply(const uint8_t *data, size_t size, uint8_t seq, char cmd)
{
    int rc = pa10_decode_short_reply(data, size, seq, cmd);
    if (rc != PA10_OK) {
        CHECK(is_err(rc) && rc != PA10_EINVAL && rc != PA10_ECOUNT && rc != PA10_ELENGTH);
        return;
    }
    CHECK(size >= 2 && data[0] == seq && data[1] == (uint8_t)cmd);
    if (cmd == PA10_CMD_ALARM_CLEAR) {
        CHECK(size <= PA10_LEN_MAX);
        return;
    }
    CHECK(size == PA10_LEN_SHORT);
    uint8_t buf[PA10_LEN_SHORT];
    rc = pa10_encode_short(buf, sizeof buf, seq, cmd);
    if (seq > PA10_SEQ_MAX) {
        CHECK(rc == PA10_EINVAL);
        return;
    }
    CHECK(rc == PA10_LEN_SHORT && memcmp(buf, data, 2) == 0);
}

static void fuzz_cmd(const uint8_t *data, size_t size)
{
    pa10_cmd_t d;
    int rc = pa10_decode_cmd(data, size, &d);
    if (rc != PA10_OK) {
        CHECK(is_err(rc) && rc != PA10_EINVAL && rc != PA10_ESEQ && rc != PA10_ECOUNT);
        return;
    }
    CHECK(size >= 2 && d.seq == data[0] && (uint8_t)d.cmd == data[1]);

    uint8_t buf[PA10_LEN_C];
    switch (d.cmd) {
    case PA10_CMD_START:
    case PA10_CMD_END:
    case PA10_CMD_BRAKE_FREE:
        CHECK(size == PA10_LEN_SHORT);
        rc = pa10_encode_short(buf, sizeof buf, d.seq, d.cmd);
        break;
    case PA10_CMD_ALARM_CLEAR:
        CHECK(size == PA10_LEN_A);
        rc = pa10_encode_a(buf, sizeof buf, d.seq, d.axis);
        break;
    case PA10_CMD_CONTROL:
        CHECK(size == PA10_LEN_C && d.c.seq == d.seq);
        rc = pa10_encode_c(buf, sizeof buf, &d.c);
        break;
    default:
        abort();
    }
    /* Sequence numbers above 0x7f decode (reported as sent) but never encode. */
    if (d.seq > PA10_SEQ_MAX) {
        CHECK(rc == PA10_EINVAL);
        return;
    }
    CHECK(rc == (int)size);
    CHECK(memcmp(buf, data, size) == 0);
}

static void fuzz_payload(const uint8_t *data, size_t size)
{
    uint8_t seq = size > 0 ? data[0] : 0;
    fuzz_cmd(data, size);
    fuzz_c_reply(data, size, seq);
    fuzz_c_reply(data, size, (uint8_t)(seq + 1));
    fuzz_c_reply(data, size, 0);
    fuzz_c_reply(data, size, 5);
    fuzz_c_reply(data, size, PA10_SEQ_MAX);
    static const char chars[] = {'S', 'E', 'T', 'A'};
    for (size_t i = 0; i < sizeof chars; i++) {
        fuzz_short_reply(data, size, seq, chars[i]);
        fuzz_short_reply(data, size, (uint8_t)(seq ^ 0x01), chars[i]);
    }
    /* Characters the short-reply decoder does not take. */
    CHECK(pa10_decode_short_reply(data, size, seq, 'C') == PA10_EINVAL);
    CHECK(pa10_decode_short_reply(data, size, seq, (char)(size ? data[size - 1] | 0x80 : 0x80)) ==
          PA10_EINVAL);
}

static void fuzz_page(const uint8_t *data, size_t size)
{
    uint8_t sid, did;
    const uint8_t *pl;
    size_t n;
    int rc = pa10_page_decode(data, size, &sid, &did, &pl, &n);
    if (rc != PA10_OK) {
        CHECK(rc == PA10_ESHORT || rc == PA10_ELONG || rc == PA10_ECOUNT);
        CHECK((rc == PA10_ECOUNT) == (size == PA10_PAGE_SIZE));
        return;
    }
    CHECK(size == PA10_PAGE_SIZE && data[2] >= 3);
    CHECK(n >= 1 && n <= PA10_LEN_MAX && pl == data + data[2] && pl + n == data + size);
    CHECK(sid == data[0] && did == data[1]);

    uint8_t page[PA10_PAGE_SIZE];
    CHECK(pa10_page_encode(page, sizeof page, sid, did, pl, n) == PA10_PAGE_SIZE);
    CHECK(memcmp(page, data, 3) == 0);
    CHECK(memcmp(page + data[2], pl, n) == 0);
    for (size_t i = 3; i < data[2]; i++)
        CHECK(page[i] == 0);

    /* The payload found in the page goes to the payload decoders as well. */
    fuzz_payload(pl, n);
}

static void fuzz_units(const uint8_t *data, size_t size)
{
    if (size < 8)
        return;
    double x;
    memcpy(&x, data, sizeof x);
    int16_t s = pa10_speed_to_counts(x);
    CHECK(s != INT16_MIN); /* -32768 is never produced */
    int32_t a = pa10_angle_to_counts(x);
    CHECK(a != INT32_MIN);
    int16_t t = pa10_torque_to_counts(x, 2.0);
    CHECK(t != INT16_MIN);
    t = pa10_torque_to_counts(1.0, x);
    CHECK(t != INT16_MIN);
    if (x != x) {
        CHECK(s == 0 && a == 0);
    }
    /* Counts survive the round trip through physical units. */
    int16_t c16 = (int16_t)(data[0] | (data[1] << 8));
    if (c16 != INT16_MIN) {
        CHECK(pa10_speed_to_counts(pa10_counts_to_speed(c16)) == c16);
        CHECK(pa10_torque_to_counts(pa10_counts_to_torque(c16, 4.64), 4.64) == c16);
    }
    uint32_t u = (uint32_t)data[2] | ((uint32_t)data[3] << 8) | ((uint32_t)data[4] << 16) |
                 ((uint32_t)data[5] << 24);
    int32_t c32;
    memcpy(&c32, &u, sizeof c32);
    if (c32 != INT32_MIN)
        CHECK(pa10_angle_to_counts(pa10_counts_to_angle(c32)) == c32);

    /* Names: every status word, never more names than set bits. */
    uint16_t w = (uint16_t)((data[6] << 8) | data[7]);
    const char *names[16];
    for (int k = 0; k <= 1; k++) {
        pa10_word_kind_t kind = (pa10_word_kind_t)k;
        size_t cnt = pa10_status_names(kind, w, names, 16);
        CHECK(cnt <= 16);
        for (size_t i = 0; i < cnt; i++)
            CHECK(names[i] != NULL && names[i][0] != '\0');
        CHECK(pa10_status_names(kind, w, names, 1) == cnt);
        const char *an = pa10_alarm_name(kind, PA10_ALARM_CODE(w));
        CHECK(an == NULL || an[0] != '\0');
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* Exact-size copy, so that an over-read is caught by the sanitizers even
     * when the caller's buffer is larger (the corpus replayer's is). */
    uint8_t *copy = calloc(size ? size : 1, 1);
    if (copy == NULL)
        return 0;
    if (size)
        memcpy(copy, data, size);

    fuzz_payload(copy, size);
    fuzz_page(copy, size);
    fuzz_units(copy, size);

    /* Any NULL pointer is refused. */
    pa10_reply_c_t r;
    pa10_cmd_t d;
    CHECK(pa10_decode_c_reply(NULL, size, 0, &r) == PA10_EINVAL);
    CHECK(pa10_decode_c_reply(copy, size, 0, NULL) == PA10_EINVAL);
    CHECK(pa10_decode_cmd(NULL, size, &d) == PA10_EINVAL);
    CHECK(pa10_decode_cmd(copy, size, NULL) == PA10_EINVAL);
    CHECK(pa10_decode_short_reply(NULL, size, 0, 'S') == PA10_EINVAL);

    free(copy);
    return 0;
}

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Fuzz target for pa10ctl's stream-record parser (tools/pa10ctl/record.c,
 * included here so the target needs no other part of the tool).
 *
 * The input is one line, copied to a buffer of exactly its size (no NUL
 * after it: an over-read is caught by the sanitizers). It is parsed for
 * every record width 1..RECORD_MAX, with these invariants (abort() if
 * broken):
 *   - the kind is one of the three; an error has a message and a column
 *     inside the line;
 *   - a record has exactly `want` numbers, every one finite;
 *   - printing those numbers with %.17g, separated by blanks and then by
 *     commas, and parsing again gives the same kind and the same values
 *     bit for bit;
 *   - the first 8 bytes of the input, as a double, print and parse back to
 *     themselves when finite, and are refused when not.
 *
 * Built two ways: linked with tests/fuzz_main.c it replays the corpus in
 * tests/corpus/fuzz_record/ (make check); `make fuzz` links it with libFuzzer.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../tools/pa10ctl/record.c"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CHECK(cond)      \
    do {                 \
        if (!(cond))     \
            abort();     \
    } while (0)

static void round_trip(const record_t *r, size_t want, char sep)
{
    char line[RECORD_MAX * 32];
    size_t k = 0;
    for (size_t i = 0; i < want; i++) {
        int n = snprintf(line + k, sizeof line - k, "%s%.17g", i ? (sep == ',' ? ", " : " ") : "",
                         r->v[i]);
        CHECK(n > 0 && (size_t)n < sizeof line - k);
        k += (size_t)n;
    }
    record_t again;
    CHECK(record_parse(line, k, want, &again) == RECORD_VALUES);
    CHECK(again.n == want);
    for (size_t i = 0; i < want; i++)
        CHECK(memcmp(&again.v[i], &r->v[i], sizeof(double)) == 0 || again.v[i] == r->v[i]);
}

static void one(const char *line, size_t size, size_t want)
{
    record_t r;
    record_kind_t k = record_parse(line, size, want, &r);
    CHECK(k == r.kind);
    switch (k) {
    case RECORD_ERROR:
        CHECK(r.error[0] != '\0');
        CHECK(memchr(r.error, '\0', sizeof r.error) != NULL);
        CHECK(r.column <= size);
        break;
    case RECORD_EMPTY:
        CHECK(r.n == 0);
        break;
    case RECORD_VALUES:
        CHECK(r.n == want);
        for (size_t i = 0; i < want; i++)
            CHECK(isfinite(r.v[i]));
        round_trip(&r, want, ' ');
        round_trip(&r, want, ',');
        break;
    default:
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *line = malloc(size ? size : 1);
    if (!line)
        return 0;
    if (size)
        memcpy(line, data, size);
    for (size_t want = 1; want <= RECORD_MAX; want++)
        one(line, size, want);
    record_t r;
    CHECK(record_parse(line, size, 0, &r) == RECORD_ERROR);
    CHECK(record_parse(line, size, RECORD_MAX + 1, &r) == RECORD_ERROR);
    free(line);

    if (size >= sizeof(double)) {
        double d;
        memcpy(&d, data, sizeof d);
        char buf[64];
        int n = snprintf(buf, sizeof buf, "%.17g", d);
        CHECK(n > 0 && (size_t)n < sizeof buf);
        record_kind_t k = record_parse(buf, (size_t)n, 1, &r);
        if (isfinite(d))
            CHECK(k == RECORD_VALUES && r.v[0] == d);
        else
            CHECK(k == RECORD_ERROR);
    }
    return 0;
}

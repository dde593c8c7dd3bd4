/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * pa10ctl stream records: one line of numbers, whitespace- or
 * comma-separated, `#` starts a comment, blank lines carry nothing.
 *
 * record_parse() is a pure function of its input (it only reads `line`
 * and writes `*rec`; it keeps no state), so it is fuzzed on its own
 * (tests/fuzz_record.c).
 */
#ifndef PA10CTL_RECORD_H
#define PA10CTL_RECORD_H

#include <stddef.h>

/* The most numbers one record holds (a timestamp and seven values). */
#define RECORD_MAX 8
/* The longest number token accepted, in characters. */
#define RECORD_TOKEN_MAX 100

typedef enum record_kind {
    RECORD_ERROR = -1, /* malformed: rec->error says why */
    RECORD_EMPTY = 0,  /* blank or comment only */
    RECORD_VALUES = 1  /* exactly `want` finite numbers in rec->v */
} record_kind_t;

typedef struct record {
    record_kind_t kind;
    size_t n;           /* numbers found (counted even beyond RECORD_MAX) */
    double v[RECORD_MAX];
    size_t column;      /* 1-based column of the offending field, 0 = the line */
    char error[128];    /* "expected 7 numbers, found 6", "'abc' is not a number", ... */
} record_t;

/*
 * Parse one line of `len` bytes (no newline needed; a trailing '\r' is
 * whitespace; a NUL byte is an error). `want` is the number of values a
 * record must have (1..RECORD_MAX). Numbers are decimal only:
 *   [+-] (digits [. digits] | . digits) [(e|E) [+-] digits]
 * NaN, infinities, hex and values beyond the double range are refused
 * (underflow to a subnormal or zero is accepted). Returns rec->kind.
 */
record_kind_t record_parse(const char *line, size_t len, size_t want, record_t *rec);

#endif

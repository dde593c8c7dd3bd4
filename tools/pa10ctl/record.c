/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * pa10ctl stream-record parser (record.h): one line in, up to RECORD_MAX
 * finite doubles out, or a message naming the offending field. Pure: no
 * state, no I/O; tests/fuzz_record.c includes this file directly.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "record.h"

static bool is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

static bool is_digit(char c)
{
    return c >= '0' && c <= '9';
}

static bool ends_token(char c)
{
    return is_space(c) || c == ',' || c == '#';
}

/* The decimal grammar of record.h, over the whole token. */
static bool decimal_syntax(const char *s, size_t n)
{
    size_t i = 0, digits = 0;
    if (i < n && (s[i] == '+' || s[i] == '-'))
        i++;
    while (i < n && is_digit(s[i])) {
        i++;
        digits++;
    }
    if (i < n && s[i] == '.') {
        i++;
        while (i < n && is_digit(s[i])) {
            i++;
            digits++;
        }
    }
    if (digits == 0)
        return false;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < n && (s[i] == '+' || s[i] == '-'))
            i++;
        size_t ed = 0;
        while (i < n && is_digit(s[i])) {
            i++;
            ed++;
        }
        if (ed == 0)
            return false;
    }
    return i == n;
}

/* Case-insensitive: is the token (sign allowed) this word? */
static bool is_word(const char *s, size_t n, const char *word)
{
    if (n > 0 && (s[0] == '+' || s[0] == '-')) {
        s++;
        n--;
    }
    size_t w = strlen(word);
    if (n != w)
        return false;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
        if (c != word[i])
            return false;
    }
    return true;
}

/* Copy a token for a message: at most 32 characters, non-printables as '?'. */
static void show(char *dst, size_t cap, const char *s, size_t n)
{
    size_t k = 0;
    for (size_t i = 0; i < n && k + 4 < cap && i < 32; i++) {
        unsigned char c = (unsigned char)s[i];
        dst[k++] = (c >= 0x20 && c < 0x7f) ? (char)c : '?';
    }
    if (n > 32 && k + 4 < cap) {
        memcpy(dst + k, "...", 3);
        k += 3;
    }
    dst[k] = '\0';
}

static record_kind_t fail(record_t *rec, size_t column, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static record_kind_t fail(record_t *rec, size_t column, const char *fmt, ...)
{
    rec->kind = RECORD_ERROR;
    rec->column = column;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(rec->error, sizeof rec->error, fmt, ap);
    va_end(ap);
    return RECORD_ERROR;
}

/* One number token; 0 and *out set, or -1 after fail(). */
static int parse_token(record_t *rec, const char *s, size_t n, size_t column, double *out)
{
    char shown[40];
    show(shown, sizeof shown, s, n);
    if (n > RECORD_TOKEN_MAX) {
        fail(rec, column, "number too long: '%s'", shown);
        return -1;
    }
    if (!decimal_syntax(s, n)) {
        if (is_word(s, n, "nan"))
            fail(rec, column, "'%s': NaN is not allowed", shown);
        else if (is_word(s, n, "inf") || is_word(s, n, "infinity"))
            fail(rec, column, "'%s': infinity is not allowed", shown);
        else
            fail(rec, column, "'%s' is not a number", shown);
        return -1;
    }
    char buf[RECORD_TOKEN_MAX + 1];
    memcpy(buf, s, n);
    buf[n] = '\0';
    int saved = errno;
    errno = 0;
    char *end;
    double v = strtod(buf, &end);
    int e = errno;
    errno = saved;
    if (end != buf + n) {
        fail(rec, column, "'%s' is not a number", shown);
        return -1;
    }
    if (!isfinite(v) || (e == ERANGE && fabs(v) > 1.0)) {
        fail(rec, column, "'%s' is out of the double range", shown);
        return -1;
    }
    *out = v; /* ERANGE on underflow: the rounded tiny value is fine */
    return 0;
}

record_kind_t record_parse(const char *line, size_t len, size_t want, record_t *rec)
{
    enum { NONE, FIELD, COMMA } prev = NONE;
    size_t comma_col = 0;
    memset(rec, 0, sizeof *rec);
    rec->kind = RECORD_ERROR;
    if (!line && len)
        return fail(rec, 0, "%s", "no line");
    if (want == 0 || want > RECORD_MAX)
        return fail(rec, 0, "%s", "bad record width");

    size_t i = 0;
    while (i < len) {
        char c = line[i];
        if (c == '\0')
            return fail(rec, i + 1, "%s", "NUL byte in the line");
        if (is_space(c)) {
            i++;
            continue;
        }
        if (c == '#')
            break;
        if (c == ',') {
            if (prev != FIELD)
                return fail(rec, i + 1, "%s", "empty field before ','");
            prev = COMMA;
            comma_col = i + 1;
            i++;
            continue;
        }
        size_t start = i;
        while (i < len && line[i] != '\0' && !ends_token(line[i]))
            i++;
        if (i < len && line[i] == '\0')
            return fail(rec, i + 1, "%s", "NUL byte in the line");
        double v;
        if (parse_token(rec, line + start, i - start, start + 1, &v) != 0)
            return RECORD_ERROR;
        if (rec->n < RECORD_MAX)
            rec->v[rec->n] = v;
        rec->n++;
        prev = FIELD;
    }
    if (prev == COMMA)
        return fail(rec, comma_col, "%s", "empty field after ','");
    if (rec->n == 0) {
        rec->kind = RECORD_EMPTY;
        return RECORD_EMPTY;
    }
    if (rec->n != want) {
        rec->kind = RECORD_ERROR;
        rec->column = 0;
        snprintf(rec->error, sizeof rec->error, "expected %zu numbers, found %zu", want, rec->n);
        return RECORD_ERROR;
    }
    rec->kind = RECORD_VALUES;
    return RECORD_VALUES;
}

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10: numbers read and written the same way in every locale.
 *
 * strtod and printf's %g follow LC_NUMERIC, so a program that calls
 * setlocale(LC_ALL, "") under a comma-decimal locale would refuse
 * "lag=0.02", accept "0,5" and write "timeout=0,005". The drivers use these
 * helpers instead: the C syntax alone, in every locale.
 */
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

static bool is_digit(char c)
{
    return c >= '0' && c <= '9';
}

/* 10^e, exact for 0 <= e <= 22. */
static double pow10_exact(int e)
{
    double p = 1.0;
    for (int i = 0; i < e; i++)
        p *= 10.0;
    return p;
}

/* Digits of [p, ...) into *m (the first 19 significant), *drop counts the others. */
static const char *digits(const char *p, uint64_t *m, int *nsig, int *drop, bool *any)
{
    for (; is_digit(*p); p++) {
        *any = true;
        if (*nsig < 19) {
            *m = *m * 10u + (uint64_t)(*p - '0');
            if (*m)
                (*nsig)++;
        } else {
            (*drop)++;
        }
    }
    return p;
}

/* The "C" locale, made once (NULL if it cannot be made). */
static locale_t c_locale(void)
{
    static locale_t c;
    if (!c)
        c = newlocale(LC_ALL_MASK, "C", (locale_t)0);
    return c;
}

/*
 * The value of text [s, end) (already checked to be C syntax), which is
 * m * 10^e: exact arithmetic when both are small (the common case), else
 * the C library's correctly rounded conversion in the "C" locale.
 */
static double scale10(const char *s, const char *end, uint64_t m, int e, int drop)
{
    if (m == 0)
        return 0.0;
    if (!drop && m < (1ull << 53) && e >= -22 && e <= 22)
        return e >= 0 ? (double)m * pow10_exact(e) : (double)m / pow10_exact(-e);
    char text[128];
    size_t n = (size_t)(end - s);
    locale_t c = c_locale();
    if (c && n < sizeof text) {
        memcpy(text, s, n);
        text[n] = '\0';
        return fabs(strtod_l(text, NULL, c));
    }
    if (e > 400)
        return HUGE_VAL;
    if (e < -400)
        return 0.0;
    return (double)((long double)m * powl(10.0L, (long double)e));
}

/* Append c to buf (cap bytes, kept terminated; what does not fit is dropped). */
static void tmp2buf(char *buf, size_t cap, size_t *o, char c)
{
    if (*o + 1 < cap) {
        buf[(*o)++] = c;
        buf[*o] = '\0';
    }
}

int pa10_num_parse(const char *s, double *out, const char **end)
{
    const char *p = s;
    bool neg = false, any = false;
    if (*p == '-' || *p == '+')
        neg = *p++ == '-';
    uint64_t m = 0;
    int nsig = 0, drop = 0, frac0 = 0;
    p = digits(p, &m, &nsig, &drop, &any);
    int e = drop;
    if (*p == '.') {
        const char *f = ++p;
        int before = drop;
        p = digits(p, &m, &nsig, &drop, &any);
        /* fraction digits kept lower the exponent; dropped ones do not count */
        frac0 = (int)(p - f) - (drop - before);
        e = before;
    }
    if (!any)
        return PA10_EINVAL;
    e -= frac0;
    if (*p == 'e' || *p == 'E') {
        const char *q = p + 1;
        bool eneg = false;
        if (*q == '-' || *q == '+')
            eneg = *q++ == '-';
        if (is_digit(*q)) {
            int x = 0;
            for (; is_digit(*q); q++)
                if (x < 10000)
                    x = x * 10 + (*q - '0');
            e += eneg ? -x : x;
            p = q;
        }
    }
    double v = scale10(s, p, m, e, drop);
    if (!isfinite(v))
        return PA10_ERANGE;
    *out = neg ? -v : v;
    if (end)
        *end = p;
    return PA10_OK;
}

int pa10_num_parse_all(const char *s, double *out)
{
    const char *e;
    double v;
    int rc = pa10_num_parse(s, &v, &e);
    if (rc)
        return rc;
    if (*e)
        return PA10_EINVAL;
    *out = v;
    return PA10_OK;
}

const char *pa10_num_format(char *buf, size_t cap, int prec, double d)
{
    if (!cap)
        return buf;
    char tmp[64];
    int n = snprintf(tmp, sizeof tmp, "%.*g", prec, d);
    buf[0] = '\0';
    if (n < 0 || (size_t)n >= sizeof tmp)
        return buf;
    /* %g writes [-]digits[POINT digits][e±digits] (or inf, nan); POINT is
     * the locale's, one or more bytes that are not digits: write '.'. */
    size_t o = 0;
    const char *p = tmp;
    if (*p == '-')
        tmp2buf(buf, cap, &o, *p++);
    while (is_digit(*p))
        tmp2buf(buf, cap, &o, *p++);
    if (isfinite(d) && *p && *p != 'e' && !is_digit(*p)) {
        while (*p && *p != 'e' && !is_digit(*p))
            p++;
        tmp2buf(buf, cap, &o, '.');
    }
    while (*p)
        tmp2buf(buf, cap, &o, *p++);
    return buf;
}

const char *pa10_num_shortest(char *buf, size_t cap, double d)
{
    if (d == floor(d) && fabs(d) < 1e15) {
        snprintf(buf, cap, "%.0f", d);
        return buf;
    }
    for (int prec = 1; prec <= 17; prec++) {
        double back;
        pa10_num_format(buf, cap, prec, d);
        if (pa10_num_parse_all(buf, &back) == PA10_OK && back == d)
            break;
    }
    return buf;
}

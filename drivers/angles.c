/* SPDX-License-Identifier: BSD-2-Clause */
/* libpa10: a list of seven joint angles in degrees, shared by sim: and pa10-sim --angles. */
#include <string.h>

#include "internal.h"

int pa10_parse_angles(const char *s, size_t len, double out[PA10_AXES])
{
    char buf[256];
    if (len == 0 || len >= sizeof buf)
        return PA10_EURI;
    memcpy(buf, s, len);
    buf[len] = '\0';
    const char *p = buf;
    double v[PA10_AXES];
    for (int i = 0; i < PA10_AXES; i++) {
        const char *e;
        if (pa10_num_parse(p, &v[i], &e) != PA10_OK) /* finite, locale-free */
            return PA10_EURI;
        p = e;
        if (i < PA10_AXES - 1) {
            if (*p != ',')
                return PA10_EURI;
            p++;
        }
    }
    if (*p)
        return PA10_EURI;
    for (int i = 0; i < PA10_AXES; i++)
        out[i] = v[i] * (3.14159265358979323846 / 180.0);
    return PA10_OK;
}

/* SPDX-License-Identifier: BSD-2-Clause */
/* libpa10: HOST:PORT and [IPV6]:PORT splitting, shared by udp: and pa10-sim's listen URI. */
#include <string.h>

#include "internal.h"

int pa10_split_hostport(const char *p, const char *end, char *host, size_t hcap, char *port,
                        size_t pcap, unsigned long *portnum, const char **why)
{
    const char *hb = p, *he, *colon = NULL;
    if (*p == '[') {
        hb = p + 1;
        he = memchr(hb, ']', (size_t)(end - hb));
        if (!he || he + 1 >= end || he[1] != ':') {
            *why = "want [IPV6]:PORT";
            return PA10_EURI;
        }
        colon = he + 1;
    } else {
        for (const char *c = p; c < end; c++)
            if (*c == ':')
                colon = c;
        he = colon;
        if (!colon || memchr(hb, ':', (size_t)(he - hb))) {
            *why = "want HOST:PORT (an IPv6 address goes in [brackets])";
            return PA10_EURI;
        }
    }
    size_t hl = (size_t)(he - hb), pl = (size_t)(end - colon - 1);
    if (hl == 0 || hl >= hcap || pl == 0 || pl >= pcap) {
        *why = "missing or too long host or port";
        return PA10_EURI;
    }
    memcpy(host, hb, hl);
    host[hl] = '\0';
    memcpy(port, colon + 1, pl);
    port[pl] = '\0';
    unsigned long v = 0;
    for (size_t i = 0; i < pl; i++) {
        if (port[i] < '0' || port[i] > '9' || v > 65535) {
            *why = "bad port (want 0..65535)";
            return PA10_EURI;
        }
        v = v * 10 + (unsigned long)(port[i] - '0');
    }
    if (v > 65535) {
        *why = "bad port (want 0..65535)";
        return PA10_EURI;
    }
    *portnum = v;
    return PA10_OK;
}

/*
 * libpa10 URI registry and pa10_open: the one place that knows every
 * driver. docs/transports.md has the grammar:
 *   scheme:path?key=value&key=value       a transport
 *   wrapper:URI#key=value&key=value       a wrapper around another URI
 */
#include <stdio.h>
#include <string.h>

#include <pa10/fault.h>
#include <pa10/lockstep.h>
#include <pa10/serial.h>
#include <pa10/sim_link.h>
#include <pa10/udp.h>

#include "internal.h"

typedef int (*driver_open_fn)(pa10_t *arm, void *storage, size_t size, const char *rest,
                              const pa10_transport_ops_t **ops);

static const struct driver {
    const char *scheme;
    driver_open_fn open;
} drivers[] = {
    {"sim", pa10_sim_link_open},
    {"fault", pa10_fault_open},
    {"lockstep", pa10_lockstep_open},
    {"udp", pa10_udp_open},
    {"serial", pa10_serial_open},
};

int pa10_transport_open_uri(pa10_t *arm, void *storage, size_t size, const char *uri,
                            const pa10_transport_ops_t **ops)
{
    const char *colon = strchr(uri, ':');
    if (!colon || colon == uri) {
        snprintf(arm->detail, sizeof arm->detail,
                 "'%.60s' is not a URI (want scheme:..., e.g. sim: or udp://HOST:PORT)", uri);
        return PA10_EURI;
    }
    size_t n = (size_t)(colon - uri);
    for (size_t i = 0; i < sizeof drivers / sizeof drivers[0]; i++)
        if (strlen(drivers[i].scheme) == n && !memcmp(drivers[i].scheme, uri, n))
            return drivers[i].open(arm, storage, size, colon + 1, ops);
    snprintf(arm->detail, sizeof arm->detail, "unknown transport scheme '%.*s:' (known: %s)",
             (int)(n > 40 ? 40 : n), uri, "sim: fault: lockstep: udp: serial:");
    return PA10_EURI;
}

int pa10_open_opts(pa10_t *arm, const char *uri, const pa10_options_t *opts)
{
    if (!arm || !uri)
        return PA10_EINVAL;
    memset(arm, 0, offsetof(pa10_t, transport));
    if (opts)
        arm->opt = *opts;
    else
        pa10_options_default(&arm->opt);
    if (strlen(uri) >= PA10_URI_MAX) {
        snprintf(arm->detail, sizeof arm->detail, "URI longer than %d bytes", PA10_URI_MAX - 1);
        return PA10_EURI;
    }

    size_t size;
    void *st = pa10_transport_storage(arm, &size);
    const pa10_transport_ops_t *ops;
    int rc = pa10_transport_open_uri(arm, st, size, uri, &ops);
    if (rc)
        return rc;
    pa10_clock_t clk;
    if (!ops->clock || ops->clock(st, &clk) != PA10_OK)
        pa10_host_clock(&clk);
    rc = pa10_attach(arm, ops, st, &clk, &arm->opt);
    if (rc)
        ops->close(st);
    return rc;
}

int pa10_open(pa10_t *arm, const char *uri)
{
    return pa10_open_opts(arm, uri, NULL);
}

void *pa10_transport_layer(pa10_t *arm, const pa10_transport_ops_t *want)
{
    void *st = NULL;
    const pa10_transport_ops_t *ops = pa10_get_transport(arm, &st);
    while (ops && ops != want) {
        void *in = NULL;
        ops = pa10_fault_inner(ops, st, &in);
        st = in;
    }
    return ops ? st : NULL;
}

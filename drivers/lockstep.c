/* SPDX-License-Identifier: BSD-2-Clause */
/* libpa10 `lockstep:` wrapper: a simulated host clock over a real link (see <pa10/lockstep.h>). */
#include <stdalign.h>
#include <string.h>

#include <pa10/lockstep.h>

#include "internal.h"

typedef struct lockstep {
    const pa10_transport_ops_t *inner;
    void *inner_st;
    uint64_t vtime;      /* the host's simulated clock, ns */
    uint64_t grace_ns;   /* wall-clock wait for the reply to the last command */
    uint64_t wall_limit; /* CLOCK_MONOTONIC end of the current wait */
    uint8_t seq;         /* sequence number of the last command sent */
    bool awaiting;       /* its reply has not been handed on yet */
    alignas(16) unsigned char inner_storage[];
} lockstep_t;

static uint64_t ls_now(void *ctx)
{
    return ((lockstep_t *)ctx)->vtime;
}

static int ls_sleep_until(void *ctx, uint64_t t)
{
    lockstep_t *l = ctx;
    if (t > l->vtime)
        l->vtime = t;
    return PA10_OK;
}

static int ls_send(void *st, const uint8_t *buf, size_t len)
{
    lockstep_t *l = st;
    l->awaiting = len >= 1;
    l->seq = len >= 1 ? buf[0] : 0;
    l->wall_limit = pa10_mono_ns() + l->grace_ns;
    return l->inner->send(l->inner_st, buf, len);
}

static int ls_recv(void *st, uint8_t *buf, size_t cap, uint64_t deadline)
{
    lockstep_t *l = st;
    if (l->awaiting) {
        int n = l->inner->recv(l->inner_st, buf, cap, l->wall_limit);
        if (n > 0 && buf[0] == l->seq)
            l->awaiting = false; /* the reply to the command just sent */
        if (n != PA10_ETIMEDOUT)
            return n;
        l->awaiting = false; /* not within the grace: missing */
    }
    if (deadline > l->vtime)
        l->vtime = deadline;
    return PA10_ETIMEDOUT;
}

static void ls_close(void *st)
{
    lockstep_t *l = st;
    l->inner->close(l->inner_st);
    l->awaiting = false;
}

static int ls_reopen(void *st)
{
    lockstep_t *l = st;
    l->awaiting = false;
    return l->inner->reopen ? l->inner->reopen(l->inner_st) : PA10_ENOTSUP;
}

static int ls_poll_fd(const void *st)
{
    const lockstep_t *l = st;
    return l->inner->poll_fd ? l->inner->poll_fd(l->inner_st) : -1;
}

static int ls_props(const void *st, pa10_link_props_t *p)
{
    const lockstep_t *l = st;
    memset(p, 0, sizeof *p);
    if (l->inner->props)
        l->inner->props(l->inner_st, p);
    p->virtual_time = true;
    p->max_rate = 0.0; /* simulated time: no wall-clock bit budget applies */
    return PA10_OK;
}

static int ls_clock(void *st, pa10_clock_t *clk)
{
    clk->now = ls_now;
    clk->sleep_until = ls_sleep_until;
    clk->ctx = st;
    return PA10_OK;
}

static int ls_os_error(const void *st)
{
    const lockstep_t *l = st;
    return l->inner->os_error ? l->inner->os_error(l->inner_st) : 0;
}

static const pa10_transport_ops_t lockstep_ops = {
    .name = "lockstep",
    .send = ls_send,
    .recv = ls_recv,
    .close = ls_close,
    .poll_fd = ls_poll_fd,
    .props = ls_props,
    .clock = ls_clock,
    .os_error = ls_os_error,
    .reopen = ls_reopen,
};

enum { L_GRACE };

static const pa10_driver_opt_t lockstep_opts[] = {
    [L_GRACE] = {"grace", PA10_OPT_DURATION, 0.001, 60.0, NULL, "2 s",
                 "how long, in wall-clock time, the reply to the command just sent is waited "
                 "for before it counts as missing",
                 NULL},
};

static int ls_option(void *ctx, unsigned index, const pa10_opt_value_t *v)
{
    lockstep_t *l = ctx;
    if (index == L_GRACE)
        l->grace_ns = (uint64_t)(v->d * 1e9 + 0.5);
    return PA10_OK;
}

/* Fresh wrapper state with the options after '#' (NULL: none). */
static int ls_init(pa10_t *arm, lockstep_t *l, const char *opts)
{
    memset(l, 0, sizeof *l);
    l->grace_ns = (uint64_t)(PA10_LOCKSTEP_GRACE_DEFAULT * 1e9);
    return opts ? pa10_uri_each(arm, &pa10_lockstep_driver, opts, ls_option, l) : PA10_OK;
}

/* The inner transport must keep the host's time: simulated time cannot be wrapped. */
static int ls_check_inner(pa10_t *arm, lockstep_t *l)
{
    pa10_link_props_t p;
    memset(&p, 0, sizeof p);
    if (l->inner->props && l->inner->props(l->inner_st, &p) == PA10_OK && p.virtual_time) {
        pa10_uri_error(arm, "the inner transport has simulated time already", NULL, "lockstep");
        return PA10_EURI;
    }
    return PA10_OK;
}

int pa10_lockstep_open(pa10_t *arm, void *storage, size_t size, const char *rest,
                       const pa10_transport_ops_t **ops)
{
    if (size < sizeof(lockstep_t) + 64)
        return PA10_ENOSPC;
    lockstep_t *l = storage;
    const char *hash = strrchr(rest, '#');
    size_t inner_len = hash ? (size_t)(hash - rest) : strlen(rest);
    char inner[PA10_URI_MAX];
    if (inner_len == 0 || inner_len >= sizeof inner) {
        pa10_uri_error(arm, "missing or too long inner URI (lockstep:URI#options)", NULL,
                       "lockstep");
        return PA10_EURI;
    }
    memcpy(inner, rest, inner_len);
    inner[inner_len] = '\0';
    int rc = ls_init(arm, l, hash ? hash + 1 : NULL);
    if (rc)
        return rc;
    rc = pa10_transport_open_uri(arm, l->inner_storage, size - sizeof(lockstep_t), inner,
                                 &l->inner);
    if (rc)
        return rc;
    l->inner_st = l->inner_storage;
    rc = ls_check_inner(arm, l);
    if (rc) {
        l->inner->close(l->inner_st);
        return rc;
    }
    *ops = &lockstep_ops;
    return PA10_OK;
}

int pa10_lockstep_wrap(pa10_t *arm, void *storage, size_t size, const char *opts,
                       const pa10_transport_ops_t *inner, void *inner_st,
                       const pa10_transport_ops_t **ops)
{
    if (!arm || !storage || !inner || !inner->send || !inner->recv || !inner->close || !ops)
        return PA10_EINVAL;
    if (size < sizeof(lockstep_t))
        return PA10_ENOSPC;
    lockstep_t *l = storage;
    int rc = ls_init(arm, l, opts && *opts ? opts : NULL);
    if (rc)
        return rc;
    l->inner = inner;
    l->inner_st = inner_st;
    rc = ls_check_inner(arm, l);
    if (rc)
        return rc;
    *ops = &lockstep_ops;
    return PA10_OK;
}

static const pa10_transport_ops_t *ls_inner(void *st, void **inner_st)
{
    lockstep_t *l = st;
    *inner_st = l->inner_st;
    return l->inner;
}

const pa10_driver_t pa10_lockstep_driver = {
    .scheme = "lockstep",
    .open = pa10_lockstep_open,
    .ops = &lockstep_ops,
    .opts = lockstep_opts,
    .nopts = sizeof lockstep_opts / sizeof lockstep_opts[0],
    .inner = ls_inner,
};

/* libpa10 `sim:` transport: the cabinet model in-process (docs/transports.md). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <pa10/sim_link.h>

#include "internal.h"

typedef struct sim_link {
    pa10_sim_t model;
    bool realtime;
    bool open;
    uint64_t vtime;   /* virtual clock, ns */
    uint64_t rt_base; /* realtime: host time of model time 0 */
    pa10_clock_t host;
    pa10_sim_port_t port; /* the reply waiting to be received */
} sim_link_t;

/* Bring the model's time up to the link's clock. */
static void catch_up(sim_link_t *s)
{
    if (!s->realtime)
        return;
    double t = (double)(s->host.now(s->host.ctx) - s->rt_base) * 1e-9;
    pa10_sim_state_t st;
    pa10_sim_get_state(&s->model, &st);
    if (t > st.time)
        pa10_sim_advance(&s->model, t - st.time);
}

static uint64_t vclock_now(void *ctx)
{
    return ((sim_link_t *)ctx)->vtime;
}

static int vclock_sleep_until(void *ctx, uint64_t t)
{
    sim_link_t *s = ctx;
    if (t > s->vtime) {
        pa10_sim_advance(&s->model, (double)(t - s->vtime) * 1e-9);
        s->vtime = t;
    }
    return PA10_OK;
}

static int sim_send(void *st, const uint8_t *buf, size_t len)
{
    sim_link_t *s = st;
    if (!s->open)
        return PA10_ECLOSED;
    catch_up(s);
    pa10_sim_port_send(&s->port, buf, len); /* a payload the cabinet rejects gets no reply */
    return PA10_OK;
}

static int sim_recv(void *st, uint8_t *buf, size_t cap, uint64_t deadline)
{
    sim_link_t *s = st;
    (void)deadline; /* the model replies at once, or never */
    if (!s->open)
        return PA10_ECLOSED;
    return pa10_sim_port_recv(&s->port, buf, cap);
}

static void sim_close(void *st)
{
    sim_link_t *s = st;
    s->open = false; /* the simulated arm stays as it is, for a later reopen */
    s->port.pending = 0;
}

static int sim_reopen(void *st)
{
    sim_link_t *s = st;
    s->open = true;
    s->port.pending = 0;
    return PA10_OK;
}

static int sim_clock(void *st, pa10_clock_t *clk)
{
    sim_link_t *s = st;
    if (s->realtime) {
        *clk = s->host;
    } else {
        clk->now = vclock_now;
        clk->sleep_until = vclock_sleep_until;
        clk->ctx = s;
    }
    return PA10_OK;
}

static int sim_props(const void *st, pa10_link_props_t *p)
{
    const sim_link_t *s = st;
    memset(p, 0, sizeof *p);
    p->bits_per_cycle = (PA10_LEN_C + PA10_LEN_C_REPLY_EXT) * 8;
    p->virtual_time = !s->realtime;
    return PA10_OK;
}

static const pa10_transport_ops_t sim_ops = {
    .name = "sim",
    .send = sim_send,
    .recv = sim_recv,
    .close = sim_close,
    .props = sim_props,
    .clock = sim_clock,
    .reopen = sim_reopen,
};

/* The options of a sim: URI, as parsed. */
typedef struct sim_opts {
    sim_link_t *s;
    pa10_variant_t variant;
    bool worst, has_params, has_variant, has_wd, has_lag, has_ext, has_base, ext;
    double wd, lag;
    unsigned long base;
    pa10_sim_start_t start;
} sim_opts_t;

static int sim_option(void *ctx, const pa10_uri_opt_t *o)
{
    sim_opts_t *so = ctx;
    bool b = false;
    int e = PA10_OK;
    if (pa10_uri_key_is(o, "realtime")) {
        e = pa10_uri_bool(o, &b);
        so->s->realtime = b;
    } else if (pa10_uri_key_is(o, "params")) {
        so->has_params = true;
        if (o->vlen == 5 && !memcmp(o->val, "worst", 5))
            so->worst = true;
        else if (o->vlen == 7 && !memcmp(o->val, "default", 7))
            so->worst = false;
        else
            e = PA10_EURI;
    } else if (pa10_uri_key_is(o, "variant")) {
        so->has_variant = true;
        if (o->vlen == 2 && !memcmp(o->val, "7c", 2))
            so->variant = PA10_VARIANT_7C;
        else if (o->vlen == 2 && !memcmp(o->val, "6c", 2))
            so->variant = PA10_VARIANT_6C;
        else
            e = PA10_EURI;
    } else if (pa10_uri_key_is(o, "watchdog")) {
        e = pa10_uri_duration(o, 0.001, 10.0, &so->wd);
        so->has_wd = true;
    } else if (pa10_uri_key_is(o, "lag")) {
        e = pa10_uri_duration(o, 0.0, 1.0, &so->lag);
        so->has_lag = true;
    } else if (pa10_uri_key_is(o, "angles")) {
        e = pa10_parse_angles(o->val, o->vlen, so->start.angle);
    } else if (pa10_uri_key_is(o, "extended")) {
        e = pa10_uri_bool(o, &so->ext);
        so->has_ext = true;
    } else if (pa10_uri_key_is(o, "axis_base")) {
        e = pa10_uri_uint(o, 0, 1, &so->base);
        so->has_base = true;
    } else {
        e = PA10_URI_UNKNOWN;
    }
    return e;
}

int pa10_sim_link_open(pa10_t *arm, void *storage, size_t size, const char *rest,
                       const pa10_transport_ops_t **ops)
{
    if (size < sizeof(sim_link_t))
        return PA10_ENOSPC;
    sim_link_t *s = storage;
    memset(s, 0, sizeof *s);
    pa10_sim_port_init(&s->port, &s->model, 0);
    pa10_host_clock(&s->host);
    s->realtime = arm->opt.realtime;

    if (*rest && *rest != '?') {
        pa10_uri_error(arm, "unexpected path (sim: takes only ?options)", NULL, "sim");
        return PA10_EURI;
    }
    if (*rest == '?')
        rest++;

    sim_opts_t so;
    memset(&so, 0, sizeof so);
    so.s = s;
    so.variant = arm->opt.joints.variant ? arm->opt.joints.variant : PA10_VARIANT_7C;
    so.base = 1;
    int r = pa10_uri_each(arm, "sim", rest, sim_option, &so);
    if (r)
        return r;

    pa10_sim_params_t p;
    if (so.has_params && so.worst)
        pa10_sim_params_worst(&p, so.variant);
    else if (!so.has_params && arm->opt.sim_params_set)
        p = arm->opt.sim_params;
    else
        pa10_sim_params_default(&p, so.variant);
    if (so.has_variant) {
        /* the URI's variant wins over the options' parameters too */
        pa10_sim_params_t v;
        pa10_sim_params_default(&v, so.variant);
        p.joints = v.joints;
    }
    if (so.has_wd)
        p.watchdog = so.wd;
    if (so.has_lag)
        for (int i = 0; i < PA10_AXES; i++)
            p.lag[i] = so.lag;
    if (so.has_ext)
        p.extended_reply = so.ext;
    if (so.has_base)
        p.axis_base = (unsigned)so.base;
    r = pa10_sim_init(&s->model, &p, &so.start);
    if (r) {
        pa10_uri_error(arm, "start state not possible", NULL, "sim");
        return r;
    }
    s->rt_base = s->host.now(s->host.ctx);
    s->open = true;
    *ops = &sim_ops;
    return PA10_OK;
}

pa10_sim_t *pa10_sim_link_model(pa10_t *arm)
{
    sim_link_t *s = pa10_transport_layer(arm, &sim_ops);
    return s ? &s->model : NULL;
}

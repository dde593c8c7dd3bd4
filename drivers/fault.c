/* SPDX-License-Identifier: BSD-2-Clause */
/* libpa10 `fault:` wrapper: the project's one fault injector (see <pa10/fault.h>). */
#include <stdalign.h>
#include <string.h>

#include <pa10/fault.h>

#include "internal.h"

#define HELD_MAX 8

typedef struct held {
    uint64_t due;
    int len;
    uint8_t buf[PA10_LEN_MAX];
} held_t;

typedef struct fault {
    const pa10_transport_ops_t *inner;
    void *inner_st;
    pa10_clock_t clock;
    double p_drop, p_txdrop, p_delay, p_dup, p_reorder, p_corrupt, p_trunc, p_badcmd, p_seq;
    uint64_t delay_ns;
    uint64_t rng;
    pa10_fault_stats_t stats;
    held_t held[HELD_MAX];
    unsigned nheld;
    int reorder_slot; /* index of a reply held for reordering, -1 none */
    alignas(16) unsigned char inner_storage[];
} fault_t;

/* xorshift64*: small, seedable, the same sequence everywhere. */
static double rnd(fault_t *f)
{
    f->rng ^= f->rng >> 12;
    f->rng ^= f->rng << 25;
    f->rng ^= f->rng >> 27;
    return (double)((f->rng * 0x2545F4914F6CDD1DULL) >> 11) * (1.0 / 9007199254740992.0);
}

static bool chance(fault_t *f, double p)
{
    return p > 0.0 && rnd(f) < p;
}

static int hold_frame(fault_t *f, const uint8_t *buf, int len, uint64_t due)
{
    if (f->nheld >= HELD_MAX)
        return -1;
    held_t *h = &f->held[f->nheld];
    h->due = due;
    h->len = len;
    memcpy(h->buf, buf, (size_t)len);
    return (int)f->nheld++;
}

static void unhold(fault_t *f, unsigned i)
{
    memmove(&f->held[i], &f->held[i + 1], (f->nheld - i - 1) * sizeof f->held[0]);
    f->nheld--;
    if (f->reorder_slot == (int)i)
        f->reorder_slot = -1;
    else if (f->reorder_slot > (int)i)
        f->reorder_slot--;
}

static int earliest(const fault_t *f)
{
    int best = -1;
    for (unsigned i = 0; i < f->nheld; i++)
        if ((int)i != f->reorder_slot && (best < 0 || f->held[i].due < f->held[best].due))
            best = (int)i;
    return best;
}

static int deliver(fault_t *f, unsigned i, uint8_t *buf, size_t cap)
{
    int n = f->held[i].len;
    if ((size_t)n > cap) {
        unhold(f, i);
        return PA10_ENOSPC;
    }
    memcpy(buf, f->held[i].buf, (size_t)n);
    unhold(f, i);
    return n;
}

static int fault_send(void *st, const uint8_t *buf, size_t len)
{
    fault_t *f = st;
    f->stats.commands++;
    if (f->stats.cut_after && f->stats.commands > f->stats.cut_after)
        f->stats.cut = 1;
    if (f->stats.cut)
        return PA10_OK; /* swallowed: the cable is cut */
    if (chance(f, f->p_txdrop)) {
        f->stats.tx_dropped++;
        return PA10_OK;
    }
    return f->inner->send(f->inner_st, buf, len);
}

/* Apply the reply-side faults to a frame just received; returns its new length or 0 if consumed. */
static int mangle(fault_t *f, uint8_t *buf, int n, size_t cap)
{
    uint64_t t = f->clock.now(f->clock.ctx);
    if (chance(f, f->p_drop)) {
        f->stats.dropped++;
        return 0;
    }
    if (n >= 1 && chance(f, f->p_seq)) {
        buf[0] = (uint8_t)((buf[0] + 64) & PA10_SEQ_MAX);
        f->stats.seq_replaced++;
    }
    if (n >= 2 && chance(f, f->p_badcmd)) {
        buf[1] = (uint8_t)(buf[1] == 'X' ? 'Y' : 'X');
        f->stats.bad_cmd++;
    }
    if (n > 2 && chance(f, f->p_corrupt)) {
        unsigned bit = (unsigned)(rnd(f) * (double)((n - 2) * 8));
        buf[2 + bit / 8] ^= (uint8_t)(1u << (bit % 8));
        f->stats.corrupted++;
    }
    if (n > 1 && chance(f, f->p_trunc)) {
        n--;
        f->stats.truncated++;
    }
    if (chance(f, f->p_dup) && hold_frame(f, buf, n, t) >= 0)
        f->stats.duplicated++;
    if (f->delay_ns && chance(f, f->p_delay) && hold_frame(f, buf, n, t + f->delay_ns) >= 0) {
        f->stats.delayed++;
        return 0;
    }
    if (f->reorder_slot < 0 && chance(f, f->p_reorder)) {
        int slot = hold_frame(f, buf, n, UINT64_MAX);
        if (slot >= 0) {
            f->reorder_slot = slot;
            f->stats.reordered++;
            return 0;
        }
    }
    (void)cap;
    return n;
}

static int fault_recv(void *st, uint8_t *buf, size_t cap, uint64_t deadline)
{
    fault_t *f = st;
    for (;;) {
        uint64_t t = f->clock.now(f->clock.ctx);
        int e = earliest(f);
        if (e >= 0 && f->held[e].due <= t)
            return deliver(f, (unsigned)e, buf, cap);
        uint64_t until = deadline;
        if (e >= 0 && f->held[e].due < until)
            until = f->held[e].due;
        int n = f->inner->recv(f->inner_st, buf, cap, until);
        if (n == PA10_ETIMEDOUT) {
            if (e >= 0 && f->held[e].due <= deadline) {
                f->clock.sleep_until(f->clock.ctx, f->held[e].due);
                continue;
            }
            return PA10_ETIMEDOUT;
        }
        if (n <= 0)
            return n;
        if (n > PA10_LEN_MAX)
            return PA10_EPROTO; /* longer than any payload: malformed */
        f->stats.replies++;
        if (f->stats.cut)
            continue; /* nothing passes a cut cable */
        n = mangle(f, buf, n, cap);
        if (n == 0)
            continue;
        if (f->reorder_slot >= 0) {
            /* the held frame goes out right after this one */
            f->held[f->reorder_slot].due = 0;
            f->reorder_slot = -1;
        }
        return n;
    }
}

static void fault_close(void *st)
{
    fault_t *f = st;
    f->inner->close(f->inner_st);
    f->nheld = 0;
    f->reorder_slot = -1;
}

static int fault_reopen(void *st)
{
    fault_t *f = st;
    return f->inner->reopen ? f->inner->reopen(f->inner_st) : PA10_ENOTSUP;
}

static int fault_poll_fd(const void *st)
{
    const fault_t *f = st;
    return f->inner->poll_fd ? f->inner->poll_fd(f->inner_st) : -1;
}

static int fault_props(const void *st, pa10_link_props_t *p)
{
    const fault_t *f = st;
    if (f->inner->props)
        return f->inner->props(f->inner_st, p);
    memset(p, 0, sizeof *p);
    return PA10_OK;
}

static int fault_clock(void *st, pa10_clock_t *clk)
{
    fault_t *f = st;
    *clk = f->clock;
    return PA10_OK;
}

static int fault_os_error(const void *st)
{
    const fault_t *f = st;
    return f->inner->os_error ? f->inner->os_error(f->inner_st) : 0;
}

static const pa10_transport_ops_t fault_ops = {
    .name = "fault",
    .send = fault_send,
    .recv = fault_recv,
    .close = fault_close,
    .poll_fd = fault_poll_fd,
    .props = fault_props,
    .clock = fault_clock,
    .os_error = fault_os_error,
    .reopen = fault_reopen,
};

/* The options of a fault: URI, as parsed. */
typedef struct fault_opts {
    fault_t *f;
    bool delayp_set;
} fault_opts_t;

enum {
    F_DROP, F_TXDROP, F_DELAY, F_DELAYP, F_DUP, F_REORDER, F_CORRUPT, F_TRUNCATE, F_BADCMD,
    F_SEQ, F_CUT, F_SEED
};

#define PROB(key, doc) {key, PA10_OPT_REAL, 0.0, 1.0, NULL, "0", doc, NULL}
static const pa10_driver_opt_t fault_opts[] = {
    [F_DROP] = PROB("drop", "drop a reply with this probability (so for every probability below)"),
    [F_TXDROP] = PROB("txdrop", "drop a command before it reaches the cabinet"),
    [F_DELAY] = {"delay", PA10_OPT_DURATION, 0.0, 10.0, NULL, "0",
                 "hold a reply back by this long (on the inner transport's clock)", NULL},
    [F_DELAYP] = {"delayp", PA10_OPT_REAL, 0.0, 1.0, NULL, "1 with delay",
                  "probability that a reply is delayed", NULL},
    [F_DUP] = PROB("dup", "deliver a reply twice"),
    [F_REORDER] = PROB("reorder", "hold a reply back and deliver it after the next one"),
    [F_CORRUPT] = PROB("corrupt", "flip one bit in a reply's data (bytes 2..)"),
    [F_TRUNCATE] = PROB("truncate", "drop a reply's last byte"),
    [F_BADCMD] = PROB("badcmd", "replace a reply's command character"),
    [F_SEQ] = PROB("seq", "replace a reply's sequence number (by seq + 64 mod 128)"),
    [F_CUT] = {"cut", PA10_OPT_UINT, 1, 4294967295.0, NULL, "none",
               "after this many commands nothing passes either way", NULL},
    [F_SEED] = {"seed", PA10_OPT_UINT, 0, 4294967295.0, NULL, "1",
                "the generator's seed: the same seed, the same faults", NULL},
};
#undef PROB

static int fault_option(void *ctx, unsigned index, const pa10_opt_value_t *v)
{
    fault_opts_t *fo = ctx;
    fault_t *f = fo->f;
    double *prob[] = {
        [F_DROP] = &f->p_drop,       [F_TXDROP] = &f->p_txdrop,   [F_DELAYP] = &f->p_delay,
        [F_DUP] = &f->p_dup,         [F_REORDER] = &f->p_reorder, [F_CORRUPT] = &f->p_corrupt,
        [F_TRUNCATE] = &f->p_trunc,  [F_BADCMD] = &f->p_badcmd,   [F_SEQ] = &f->p_seq,
        [F_DELAY] = NULL,            [F_CUT] = NULL,              [F_SEED] = NULL,
    };
    if (prob[index])
        *prob[index] = v->d;
    if (index == F_DELAYP)
        fo->delayp_set = true;
    else if (index == F_DELAY)
        f->delay_ns = (uint64_t)(v->d * 1e9 + 0.5);
    else if (index == F_CUT)
        f->stats.cut_after = v->u;
    else if (index == F_SEED)
        f->rng = (uint64_t)v->u * 0x9E3779B97F4A7C15ULL + 1;
    return PA10_OK;
}

/* Fresh wrapper state with the options after '#' (NULL: none). */
static int fault_init(pa10_t *arm, fault_t *f, const char *opts)
{
    memset(f, 0, sizeof *f);
    f->rng = 1;
    f->reorder_slot = -1;
    fault_opts_t fo = {f, false};
    if (opts) {
        int rc = pa10_uri_each(arm, &pa10_fault_driver, opts, fault_option, &fo);
        if (rc)
            return rc;
    }
    if (f->delay_ns && !fo.delayp_set)
        f->p_delay = 1.0; /* delay= alone delays every reply */
    return PA10_OK;
}

int pa10_fault_open(pa10_t *arm, void *storage, size_t size, const char *rest,
                    const pa10_transport_ops_t **ops)
{
    if (size < sizeof(fault_t) + 64)
        return PA10_ENOSPC;
    fault_t *f = storage;

    const char *hash = strrchr(rest, '#');
    size_t inner_len = hash ? (size_t)(hash - rest) : strlen(rest);
    char inner[PA10_URI_MAX];
    if (inner_len == 0 || inner_len >= sizeof inner) {
        pa10_uri_error(arm, "missing or too long inner URI (fault:URI#options)", NULL, "fault");
        return PA10_EURI;
    }
    memcpy(inner, rest, inner_len);
    inner[inner_len] = '\0';
    int rc = fault_init(arm, f, hash ? hash + 1 : NULL);
    if (rc)
        return rc;

    rc = pa10_transport_open_uri(arm, f->inner_storage, size - sizeof(fault_t), inner,
                                 &f->inner);
    if (rc)
        return rc;
    f->inner_st = f->inner_storage;
    if (!f->inner->clock || f->inner->clock(f->inner_st, &f->clock) != PA10_OK)
        pa10_host_clock(&f->clock);
    *ops = &fault_ops;
    return PA10_OK;
}

int pa10_fault_wrap(pa10_t *arm, void *storage, size_t size, const char *opts,
                    const pa10_transport_ops_t *inner, void *inner_st,
                    const pa10_transport_ops_t **ops)
{
    if (!arm || !storage || !inner || !inner->send || !inner->recv || !inner->close || !ops)
        return PA10_EINVAL;
    if (size < sizeof(fault_t))
        return PA10_ENOSPC;
    fault_t *f = storage;
    int rc = fault_init(arm, f, opts && *opts ? opts : NULL);
    if (rc)
        return rc;
    f->inner = inner;
    f->inner_st = inner_st;
    if (!inner->clock || inner->clock(inner_st, &f->clock) != PA10_OK)
        pa10_host_clock(&f->clock);
    *ops = &fault_ops;
    return PA10_OK;
}

static const pa10_transport_ops_t *fault_inner(void *st, void **inner_st)
{
    fault_t *f = st;
    *inner_st = f->inner_st;
    return f->inner;
}

const pa10_driver_t pa10_fault_driver = {
    .scheme = "fault",
    .open = pa10_fault_open,
    .ops = &fault_ops,
    .opts = fault_opts,
    .nopts = sizeof fault_opts / sizeof fault_opts[0],
    .inner = fault_inner,
};

int pa10_fault_get_stats(pa10_t *arm, pa10_fault_stats_t *out)
{
    if (!arm || !out)
        return PA10_EINVAL;
    const fault_t *f = pa10_transport_layer(arm, &fault_ops);
    if (!f)
        return PA10_ENOTSUP;
    *out = f->stats;
    return PA10_OK;
}

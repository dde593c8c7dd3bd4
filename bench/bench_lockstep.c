/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Benchmark helper: lock-step exchanges against a running pa10-sim. Opens
 * URI at RATE with the transport's bit budget forced off (force_rate; the
 * budget would refuse a serial rate above baud/1400), resets the arm, holds
 * it for SECONDS and prints what fraction of the exchanges of the hold got
 * no good reply within the reply deadline (0.8 of the period).
 *
 *   bench_lockstep URI RATE SECONDS [PRIORITY]
 *
 * Prints one line "rate R exchanges N missing M fraction F worst_rtt_us W".
 * Link loss is effectively switched off (1000 missing replies in a row) so
 * that the count, not the supervision, ends the measurement. PRIORITY > 0
 * runs the host at SCHED_FIFO (a refusal is reported, the run goes on).
 * Exit 1 if the arm cannot be reset or a cycle fails.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include <pa10/pa10.h>

static pa10_t arm;

int main(int argc, char **argv)
{
    if (argc < 4 || argc > 5) {
        fprintf(stderr, "usage: bench_lockstep URI RATE SECONDS [PRIORITY]\n");
        return 2;
    }
    double rate = atof(argv[2]), secs = atof(argv[3]);
    if (rate < PA10_RATE_MIN || rate > 100000 || secs <= 0 || secs > 600) {
        fprintf(stderr, "bench_lockstep: RATE %g..100000, SECONDS 0..600\n", PA10_RATE_MIN);
        return 2;
    }
    if (argc == 5 && atoi(argv[4]) > 0) {
        struct sched_param sp = {.sched_priority = atoi(argv[4])};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
            fprintf(stderr, "bench_lockstep: SCHED_FIFO refused (%s)\n", strerror(errno));
        mlockall(MCL_CURRENT | MCL_FUTURE);
    }
    pa10_options_t o;
    pa10_options_default(&o);
    o.rate = rate;
    o.force_rate = true;
    o.missed_replies = 1000;
    int rc = pa10_open_opts(&arm, argv[1], &o);
    if (rc) {
        fprintf(stderr, "bench_lockstep: open %s at %g Hz: %s\n", argv[1], rate, pa10_strerror(rc));
        return 1;
    }
    rc = pa10_reset(&arm);
    if (rc) {
        fprintf(stderr, "bench_lockstep: reset at %g Hz: %s (%s)\n", rate, pa10_strerror(rc),
                pa10_error_detail(&arm));
        pa10_close(&arm);
        return 1;
    }
    pa10_link_stats_t s0, s1;
    pa10_get_link_stats(&arm, &s0);
    long n = (long)(rate * secs);
    for (long i = 0; i < n && !rc; i++)
        rc = pa10_cycle(&arm);
    pa10_get_link_stats(&arm, &s1);
    if (rc)
        fprintf(stderr, "bench_lockstep: cycle at %g Hz: %s (%s)\n", rate, pa10_strerror(rc),
                pa10_error_detail(&arm));
    unsigned long long ex = s1.exchanges - s0.exchanges, ok = s1.replies - s0.replies;
    unsigned long long miss = ex > ok ? ex - ok : 0;
    printf("rate %g exchanges %llu missing %llu fraction %.6f worst_rtt_us %.1f\n", rate, ex, miss,
           ex ? (double)miss / (double)ex : 1.0, (double)s1.worst_rtt_ns / 1e3);
    pa10_end(&arm);
    pa10_close(&arm);
    return rc ? 1 : 0;
}

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Benchmark helper: the stream writer. Writes velocity records for
 * `pa10ctl stream` on standard output at a fixed rate and timestamps each
 * one (CLOCK_MONOTONIC) as it writes it, so bench/run.sh can measure how long
 * a record takes to reach the command sent to the arm.
 *
 *   stream_writer RATE COUNT LOG [PRIORITY]
 *
 * Record k carries a code that identifies it in the command frames: E2 and
 * W2 follow two triangle waves a quarter period apart, in whole speed counts
 * (1 count = 0.0002 rad/s, amplitude 500 counts, period 2000 records), every
 * other joint 0. Consecutive records differ by one count per axis (far below
 * what the limit checker clamps in one cycle), so the command of a cycle
 * carries exactly the counts of the record it applies, and the pair
 * (E2, W2) is unique within a period. LOG receives "offset_ns X" (CLOCK_REALTIME
 * minus CLOCK_MONOTONIC, to place the writes on the trace's time scale), then
 * "k e2 w2 t_ns" per record written. PRIORITY > 0 runs the writer at
 * SCHED_FIFO (a refusal is reported and the writer goes on). A closed pipe
 * ends the writer early (exit 0, the records written are logged).
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define AMP 500
#define MAXREC 1000000

static long long t_write[MAXREC];

static long long ns_of(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
    return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* Triangle of period 4*AMP: 0 .. AMP .. -AMP .. 0. */
static int tri(long k)
{
    long p = k % (4 * AMP);
    if (p <= AMP)
        return (int)p;
    if (p <= 3 * AMP)
        return (int)(2 * AMP - p);
    return (int)(p - 4 * AMP);
}

int main(int argc, char **argv)
{
    if (argc < 4 || argc > 5) {
        fprintf(stderr, "usage: stream_writer RATE COUNT LOG [PRIORITY]\n");
        return 2;
    }
    double rate = atof(argv[1]);
    long count = atol(argv[2]);
    if (rate <= 0 || rate > 100000 || count <= 0 || count > MAXREC) {
        fprintf(stderr, "stream_writer: RATE 0..100000, COUNT 1..%d\n", MAXREC);
        return 2;
    }
    if (argc == 5 && atoi(argv[4]) > 0) {
        struct sched_param sp = {.sched_priority = atoi(argv[4])};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
            fprintf(stderr, "stream_writer: SCHED_FIFO refused (%s)\n", strerror(errno));
    }
    signal(SIGPIPE, SIG_IGN);
    long long off0 = ns_of(CLOCK_REALTIME) - ns_of(CLOCK_MONOTONIC);
    long long period = (long long)(1e9 / rate), next = ns_of(CLOCK_MONOTONIC);
    long k;
    for (k = 0; k < count; k++) {
        struct timespec ts = {(time_t)(next / 1000000000LL), (long)(next % 1000000000LL)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
        next += period;
        char line[128];
        int n = snprintf(line, sizeof line, "0 0 0 0 %.4f 0 %.4f\n", tri(k) * 0.0002,
                         tri(k + AMP) * 0.0002);
        t_write[k] = ns_of(CLOCK_MONOTONIC);
        if (write(1, line, (size_t)n) != n)
            break;
    }
    long long off1 = ns_of(CLOCK_REALTIME) - ns_of(CLOCK_MONOTONIC);
    FILE *log = fopen(argv[3], "w");
    if (!log) {
        fprintf(stderr, "stream_writer: %s: %s\n", argv[3], strerror(errno));
        return 1;
    }
    fprintf(log, "offset_ns %lld\n", off0 + (off1 - off0) / 2);
    for (long i = 0; i < k; i++)
        fprintf(log, "%ld %d %d %lld\n", i, tri(i), tri(i + AMP), t_write[i]);
    fclose(log);
    return 0;
}

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Benchmark helper: a stall probe. Runs beside a pa10ctl scenario (one per
 * CPU, at a real-time priority above the scenario's programs), sleeps 1 ms
 * in a loop and records every gap between two wake-ups longer than a
 * threshold, so that a run that ended in FAULT can be matched with a
 * platform stall seen by a program that does nothing but wake up.
 *
 *   stall_probe PRIORITY THRESHOLD_US OUT [pty]
 *
 * With `pty` the probe measures instead what a serial link over a
 * pseudo-terminal depends on: every 1 ms it writes one byte into a pty
 * pair of its own (raw mode) and waits for it on the other side; the time
 * from the write to the byte's arrival is its "gap" (the kernel hands pty
 * bytes over through a work queue at normal priority, which no priority
 * of a program can speed up).
 *
 * PRIORITY: SCHED_FIFO priority (0 keeps normal scheduling; a refused
 * priority is reported on standard error and the probe runs anyway).
 * Each gap longer than THRESHOLD_US is appended to OUT at once as a line
 *
 *   gap END_REALTIME_S GAP_MS
 *
 * (the wall-clock time the late wake-up happened, the gap's length). On
 * SIGTERM or SIGINT it appends "done LOOPS MAX_GAP_MS" and exits 0.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <errno.h>
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <poll.h>
#include <stdbool.h>
#include <sys/mman.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static long long ns_of(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
    return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* A raw pty pair: *m the master, *sl the slave. 0, or -1 with errno. */
static int pty_pair(int *m, int *sl)
{
    *m = posix_openpt(O_RDWR | O_NOCTTY);
    if (*m < 0 || grantpt(*m) != 0 || unlockpt(*m) != 0)
        return -1;
    *sl = open(ptsname(*m), O_RDWR | O_NOCTTY);
    if (*sl < 0)
        return -1;
    struct termios t;
    if (tcgetattr(*sl, &t) != 0)
        return -1;
    cfmakeraw(&t);
    return tcsetattr(*sl, TCSANOW, &t);
}

/* One byte through the pair: the time from its write to its arrival, ns (-1 on error). */
static long long pty_trip(int m, int sl)
{
    char c = 'x';
    long long t0 = ns_of(CLOCK_MONOTONIC);
    if (write(m, &c, 1) != 1)
        return -1;
    struct pollfd p = {.fd = sl, .events = POLLIN};
    if (poll(&p, 1, 1000) != 1 || read(sl, &c, 1) != 1)
        return -1;
    return ns_of(CLOCK_MONOTONIC) - t0;
}

int main(int argc, char **argv)
{
    if (argc != 4 && !(argc == 5 && strcmp(argv[4], "pty") == 0)) {
        fprintf(stderr, "usage: stall_probe PRIORITY THRESHOLD_US OUT [pty]\n");
        return 2;
    }
    bool pty = argc == 5;
    int m = -1, sl = -1;
    if (pty && pty_pair(&m, &sl) != 0) {
        fprintf(stderr, "stall_probe: pty: %s\n", strerror(errno));
        return 1;
    }
    int prio = atoi(argv[1]);
    long long threshold = atoll(argv[2]) * 1000LL;
    FILE *out = fopen(argv[3], "a");
    if (!out) {
        fprintf(stderr, "stall_probe: %s: %s\n", argv[3], strerror(errno));
        return 1;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    if (prio > 0) {
        struct sched_param sp = {.sched_priority = prio};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
            fprintf(stderr, "stall_probe: SCHED_FIFO %d refused (%s): normal priority\n", prio,
                    strerror(errno));
    }
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
        fprintf(stderr, "stall_probe: mlockall: %s\n", strerror(errno));
    fprintf(out, "start %.6f\n", (double)ns_of(CLOCK_REALTIME) / 1e9);
    fflush(out);
    long long prev = ns_of(CLOCK_MONOTONIC), max_gap = 0, loops = 0; /* prev: the sleep mode's */
    const struct timespec ms = {0, 1000000};
    while (!stop) {
        clock_nanosleep(CLOCK_MONOTONIC, 0, &ms, NULL);
        long long gap;
        if (pty) {
            gap = pty_trip(m, sl);
            if (gap < 0) {
                if (!(stop && errno == EINTR)) /* a signal to end it is no error */
                    fprintf(stderr, "stall_probe: pty: %s\n", strerror(errno));
                break;
            }
        } else {
            long long now = ns_of(CLOCK_MONOTONIC);
            gap = now - prev;
            prev = now;
        }
        loops++;
        if (gap > max_gap)
            max_gap = gap;
        if (gap > threshold) {
            fprintf(out, "gap %.6f %.3f\n", (double)ns_of(CLOCK_REALTIME) / 1e9, (double)gap / 1e6);
            fflush(out);
        }
    }
    fprintf(out, "done %lld %.3f\n", loops, (double)max_gap / 1e6);
    fclose(out);
    return 0;
}

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Benchmark: what one host cycle costs on the CPU, against baselines
 * measured in the same run. Prints nanoseconds per operation and ratios.
 *
 *   baseline   encode one C command and decode one C reply (the codec alone)
 *   limits     one limit-checker pass over seven axes
 *   sim        the cabinet model handling one C and advancing 1 ms
 *   cycle      one pa10_cycle on sim: in virtual time (limit check, codec,
 *              model, supervision: the whole host cycle without waiting)
 *
 * At 1 kHz the cycle's budget is 1 000 000 ns; the last line prints the
 * fraction of it the host side uses. Usage: bench_cycle [iterations]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <pa10/pa10.h>
#include <pa10/sim.h>

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static volatile int sink;

static double bench_codec(long n)
{
    pa10_cmd_c_t c;
    memset(&c, 0, sizeof c);
    pa10_reply_c_t r;
    memset(&r, 0, sizeof r);
    uint8_t cbuf[PA10_LEN_C], rbuf[PA10_LEN_C_REPLY];
    pa10_encode_c_reply(rbuf, sizeof rbuf, &r);
    double t0 = now_ns();
    for (long i = 0; i < n; i++) {
        c.seq = (uint8_t)(i & PA10_SEQ_MAX);
        c.axis[0].speed = (int16_t)(i & 1023);
        sink += pa10_encode_c(cbuf, sizeof cbuf, &c);
        rbuf[0] = c.seq;
        sink += pa10_decode_c_reply(rbuf, sizeof rbuf, c.seq, &r);
    }
    return (now_ns() - t0) / (double)n;
}

static double bench_limits(long n)
{
    pa10_joint_table_t t;
    pa10_joints_default(&t, PA10_VARIANT_7C);
    pa10_limit_params_t p;
    pa10_limit_params_default(&p, 0.001);
    double prev[7] = {0}, angle[7] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7}, sp[7], cmd[7];
    int16_t counts[7];
    pa10_limit_counters_t cnt;
    memset(&cnt, 0, sizeof cnt);
    double t0 = now_ns();
    for (long i = 0; i < n; i++) {
        for (int k = 0; k < 7; k++)
            sp[k] = (i & 64) ? 3.0 : -3.0;
        pa10_limit_check(&t, &p, prev, angle, sp, cmd, counts, &cnt);
        memcpy(prev, cmd, sizeof prev);
        sink += counts[0];
    }
    return (now_ns() - t0) / (double)n;
}

static double bench_sim(long n)
{
    static pa10_sim_t s;
    pa10_sim_init(&s, NULL, NULL);
    uint8_t buf[PA10_LEN_C], rep[PA10_LEN_C_REPLY_EXT];
    pa10_encode_short(buf, sizeof buf, 0, PA10_CMD_START);
    pa10_sim_handle(&s, buf, PA10_LEN_SHORT, rep, sizeof rep);
    pa10_cmd_c_t c;
    memset(&c, 0, sizeof c);
    for (int k = 0; k < 7; k++)
        c.axis[k].word = PA10_WORD_VELOCITY;
    double t0 = now_ns();
    for (long i = 0; i < n; i++) {
        c.seq = (uint8_t)(i & PA10_SEQ_MAX);
        c.axis[0].speed = (int16_t)((i & 1024) ? 500 : -500);
        pa10_encode_c(buf, sizeof buf, &c);
        sink += pa10_sim_handle(&s, buf, sizeof buf, rep, sizeof rep);
        pa10_sim_advance(&s, 0.001);
    }
    return (now_ns() - t0) / (double)n;
}

static double bench_arm(long n)
{
    static pa10_t arm;
    if (pa10_open(&arm, "sim:") || pa10_init(&arm) || pa10_on(&arm)) {
        fprintf(stderr, "bench_cycle: cannot start the arm on sim:\n");
        exit(1);
    }
    double v[7] = {0};
    double t0 = now_ns();
    for (long i = 0; i < n; i++) {
        v[0] = (i & 1024) ? 0.2 : -0.2;
        pa10_set_velocity(&arm, v);
        sink += pa10_cycle(&arm);
    }
    double dt = (now_ns() - t0) / (double)n;
    pa10_end(&arm);
    pa10_close(&arm);
    return dt;
}

int main(int argc, char **argv)
{
    long n = argc > 1 ? strtol(argv[1], NULL, 10) : 200000;
    if (n <= 0)
        n = 200000;
    double base = bench_codec(n);
    double lim = bench_limits(n);
    double sim = bench_sim(n / 4);
    double cyc = bench_arm(n / 4);
    printf("iterations        %ld\n", n);
    printf("baseline (codec)  %8.1f ns   1.00x\n", base);
    printf("limit checker     %8.1f ns  %5.2fx baseline\n", lim, lim / base);
    printf("cabinet model     %8.1f ns  %5.2fx baseline\n", sim, sim / base);
    printf("host cycle (sim:) %8.1f ns  %5.2fx baseline  (includes the model)\n", cyc, cyc / base);
    printf("host cycle less model: %.1f ns = %.4f%% of a 1 kHz period\n", cyc - sim,
           (cyc - sim) / 1e6 * 100.0);
    return 0;
}

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Benchmark program: N host cycles of steady streaming on sim: in virtual
 * time, for bench/run.sh to measure under callgrind (instructions per cycle,
 * N against 2N cycles so that the start-up cancels out) and to count heap
 * allocations per cycle itself.
 *
 *   bench_steady mid|near N
 *
 *   mid    every joint moves slowly around the middle of its range
 *   near   S1 is pushed against its upper software limit, so the limit
 *          checker clamps and brakes every cycle
 *
 * Prints "allocations N per-cycle X" for the N measured cycles. The heap
 * calls are counted by wrapping glibc's allocator in this executable; the
 * program checks first that the counter sees an allocation and exits 1
 * when it cannot count (a counter that silently reads zero would prove
 * nothing).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <pa10/pa10.h>

/* glibc's own entry points; this executable's malloc & co. count and forward. */
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t m);
extern void *__libc_realloc(void *p, size_t n);
extern void __libc_free(void *p);

static volatile unsigned long allocs;

void *malloc(size_t n);
void *calloc(size_t n, size_t m);
void *realloc(void *p, size_t n);
void free(void *p);

void *malloc(size_t n)
{
    allocs++;
    return __libc_malloc(n);
}

void *calloc(size_t n, size_t m)
{
    allocs++;
    return __libc_calloc(n, m);
}

void *realloc(void *p, size_t n)
{
    allocs++;
    return __libc_realloc(p, n);
}

void free(void *p)
{
    __libc_free(p);
}

static void *(*volatile probe)(size_t) = malloc;

static pa10_t arm;

int main(int argc, char **argv)
{
    if (argc != 3 || (strcmp(argv[1], "mid") && strcmp(argv[1], "near"))) {
        fprintf(stderr, "usage: bench_steady mid|near CYCLES\n");
        return 2;
    }
    bool near = !strcmp(argv[1], "near");
    char *end;
    long n = strtol(argv[2], &end, 10);
    if (*end || n <= 0 || n > 100000000) {
        fprintf(stderr, "bench_steady: CYCLES must be 1..100000000\n");
        return 2;
    }
    unsigned long before = allocs;
    free(probe(16));
    if (allocs != before + 1) {
        fprintf(stderr, "bench_steady: the allocation counter does not count\n");
        return 1;
    }

    if (pa10_open(&arm, "sim:") || pa10_init(&arm) || pa10_on(&arm)) {
        fprintf(stderr, "bench_steady: cannot start the arm on sim: %s\n", pa10_error_detail(&arm));
        return 1;
    }
    double v[PA10_AXES] = {0};
    if (near) { /* drive S1 into its upper limit first */
        v[0] = 1.0;
        for (int i = 0; i < 6000; i++) {
            pa10_set_velocity(&arm, v);
            pa10_cycle(&arm);
        }
    }
    unsigned long a0 = allocs;
    for (long i = 0; i < n; i++) {
        for (int k = 0; k < PA10_AXES; k++)
            v[k] = near && k == 0 ? 1.0 : 0.05 * sin(0.002 * (double)i + k);
        pa10_set_velocity(&arm, v);
        if (pa10_cycle(&arm)) {
            fprintf(stderr, "bench_steady: cycle %ld failed: %s\n", i, pa10_error_detail(&arm));
            return 1;
        }
    }
    unsigned long a = allocs - a0;
    printf("allocations %lu per-cycle %.6f\n", a, (double)a / (double)n);
    pa10_end(&arm);
    pa10_close(&arm);
    return 0;
}

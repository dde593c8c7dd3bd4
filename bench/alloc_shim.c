/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Benchmark helper: an LD_PRELOAD shim that counts the heap allocations of
 * every process it is loaded into (bench/run.sh uses it on a pa10ctl
 * session while it streams). Built as $(O)/bench/alloc_shim.so.
 *
 *   PA10_BENCH_ALLOC_DIR=DIR LD_PRELOAD=.../alloc_shim.so program ...
 *
 * Each process (after every exec) creates DIR/PID.alloc, a small file
 * mapped shared, holding one line that the shim rewrites in place:
 *
 *   pid=PID probe=1 allocs=N frees=F
 *
 * allocs counts malloc, calloc, realloc, posix_memalign, aligned_alloc,
 * memalign, valloc and pvalloc (glibc routes its own internal allocations,
 * fopen's or strdup's, through these symbols too); frees counts free. Reading
 * the file twice gives the allocations in between, without stopping the
 * process.
 *
 * The shim refuses to pretend: probe=1 only if, in that process, the symbol
 * "malloc" that the dynamic linker resolves for everybody is the shim's own
 * and a test allocation through it was counted; otherwise probe=0 and
 * bench/run.sh reports no figure. A process that does not have the file was
 * not loaded with the shim (a static binary, a cleared environment), and
 * gets no figure either. Forwarding uses glibc's __libc_* entry points, so
 * the shim is glibc-only.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <dlfcn.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t m);
extern void *__libc_realloc(void *p, size_t n);
extern void *__libc_memalign(size_t align, size_t n);
extern void __libc_free(void *p);

/* Not declared by <stdlib.h> in every configuration. */
void *memalign(size_t align, size_t n);
void *pvalloc(size_t n);

#define LINE_MAX_LEN 96
/* The library is built with -fvisibility=hidden; the interposed symbols must not be. */
#define EXPORT __attribute__((visibility("default")))

static unsigned long allocs, frees;
static int probe_ok;
static char *map; /* the process's DIR/PID.alloc, or NULL */

/* Rewrite the counter line in the mapped file (no allocation, no stdio buffer). */
static void publish(void)
{
    char *m = __atomic_load_n(&map, __ATOMIC_ACQUIRE);
    if (!m)
        return;
    char line[LINE_MAX_LEN];
    int n = snprintf(line, sizeof line, "pid=%ld probe=%d allocs=%lu frees=%lu",
                     (long)getpid(), probe_ok, __atomic_load_n(&allocs, __ATOMIC_RELAXED),
                     __atomic_load_n(&frees, __ATOMIC_RELAXED));
    if (n < 0 || n >= LINE_MAX_LEN - 1)
        return;
    memset(line + n, ' ', (size_t)(LINE_MAX_LEN - 1 - n));
    line[LINE_MAX_LEN - 1] = '\n';
    memcpy(m, line, LINE_MAX_LEN);
}

/*
 * Only the counter increments in the allocation path; the file is refreshed
 * from a thread of its own every 10 ms (and at exit), so an allocation costs
 * one atomic add and the measured process keeps its timing.
 */
static void count(unsigned long *c)
{
    __atomic_add_fetch(c, 1, __ATOMIC_RELAXED);
}

EXPORT void *malloc(size_t n)
{
    count(&allocs);
    return __libc_malloc(n);
}

EXPORT void *calloc(size_t n, size_t m)
{
    count(&allocs);
    return __libc_calloc(n, m);
}

EXPORT void *realloc(void *p, size_t n)
{
    count(&allocs);
    return __libc_realloc(p, n);
}

EXPORT void free(void *p)
{
    if (p)
        count(&frees);
    __libc_free(p);
}

EXPORT void *memalign(size_t align, size_t n)
{
    count(&allocs);
    return __libc_memalign(align, n);
}

EXPORT void *aligned_alloc(size_t align, size_t n)
{
    count(&allocs);
    return __libc_memalign(align, n);
}

EXPORT int posix_memalign(void **out, size_t align, size_t n)
{
    count(&allocs);
    void *p = __libc_memalign(align, n);
    if (!p)
        return 12; /* ENOMEM */
    *out = p;
    return 0;
}

EXPORT void *valloc(size_t n)
{
    count(&allocs);
    return __libc_memalign((size_t)sysconf(_SC_PAGESIZE), n);
}

EXPORT void *pvalloc(size_t n)
{
    count(&allocs);
    size_t pg = (size_t)sysconf(_SC_PAGESIZE);
    return __libc_memalign(pg, (n + pg - 1) / pg * pg);
}

static void *publisher(void *arg)
{
    (void)arg;
    for (;;) {
        publish();
        usleep(10000);
    }
    return NULL;
}

static void at_exit_publish(void)
{
    publish();
}

/* A forked child (before its exec) must not write into its parent's file. */
static void atfork_child(void)
{
    __atomic_store_n(&map, NULL, __ATOMIC_RELEASE);
}

/* The probe: the process-wide "malloc" is this one, and it counts. */
static int probe(void)
{
    void *sym = dlsym(RTLD_DEFAULT, "malloc");
    void *(*global_malloc)(size_t);
    if (!sym || sizeof global_malloc != sizeof sym)
        return 0;
    memcpy(&global_malloc, &sym, sizeof sym); /* POSIX: a data pointer that holds a function */
    if (global_malloc != malloc)
        return 0;
    unsigned long before = __atomic_load_n(&allocs, __ATOMIC_RELAXED);
    void *p = global_malloc(24);
    unsigned long after = __atomic_load_n(&allocs, __ATOMIC_RELAXED);
    free(p);
    return p != NULL && after >= before + 1;
}

__attribute__((constructor)) static void shim_init(void)
{
    const char *dir = getenv("PA10_BENCH_ALLOC_DIR");
    if (!dir || !*dir)
        return;
    probe_ok = probe();
    char path[4096];
    int n = snprintf(path, sizeof path, "%s/%ld.alloc", dir, (long)getpid());
    if (n < 0 || (size_t)n >= sizeof path)
        return;
    int fd = open(path, O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0)
        return;
    if (ftruncate(fd, LINE_MAX_LEN) != 0) {
        close(fd);
        return;
    }
    void *m = mmap(NULL, LINE_MAX_LEN, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd);
    if (m == MAP_FAILED)
        return;
    __atomic_store_n(&map, (char *)m, __ATOMIC_RELEASE);
    publish();
    pthread_atfork(NULL, NULL, atfork_child);
    atexit(at_exit_publish);
    pthread_t t;
    pthread_attr_t a;
    pthread_attr_init(&a);
    pthread_attr_setdetachstate(&a, PTHREAD_CREATE_DETACHED);
    pthread_create(&t, &a, publisher, NULL);
    pthread_attr_destroy(&a);
}

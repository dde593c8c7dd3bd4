/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * A simulated cabinet behind one end of a SOCK_SEQPACKET socketpair, for
 * the link driver tests (test_arcnet.c, test_can.c): a thread reads one
 * command payload at a time through the test's own framing, advances the
 * model by one cycle period (simulated time: scheduling delays cannot trip
 * its watchdog), lets the model answer and writes the reply back through the
 * test's framing. It ends when the driver closes its end of the pair.
 */
#ifndef PA10_TESTS_LINK_MODEL_H
#define PA10_TESTS_LINK_MODEL_H

#include <pthread.h>
#include <stdint.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include <pa10/sim.h>

/* Reads one command payload from fd; returns its length, <= 0 at the end. */
typedef int (*model_read_fn)(int fd, uint8_t *payload, size_t cap);
/* Writes one reply payload to fd; returns 0 or -1. */
typedef int (*model_write_fn)(int fd, const uint8_t *payload, size_t len);

typedef struct model_server {
    int fd;           /* the test's end of the pair */
    double period;    /* s the model advances per command */
    model_read_fn rd;
    model_write_fn wr;
    pa10_sim_t sim;
    unsigned long commands, replies;
    pthread_t th;
} model_server_t;

static void *model_server_main(void *arg)
{
    model_server_t *m = arg;
    uint8_t cmd[256], rep[256];
    for (;;) {
        int n = m->rd(m->fd, cmd, sizeof cmd);
        if (n <= 0)
            break;
        m->commands++;
        pa10_sim_advance(&m->sim, m->period);
        int r = pa10_sim_handle(&m->sim, cmd, (size_t)n, rep, sizeof rep);
        if (r > 0 && m->wr(m->fd, rep, (size_t)r) == 0)
            m->replies++;
    }
    return NULL;
}

/* Socketpair, model with default parameters, thread. *driver_fd is the driver's end. */
static inline int model_server_start(model_server_t *m, double period, model_read_fn rd,
                                     model_write_fn wr, int *driver_fd)
{
    memset(m, 0, sizeof *m);
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) < 0)
        return -1;
    m->fd = sv[1];
    m->period = period;
    m->rd = rd;
    m->wr = wr;
    if (pa10_sim_init(&m->sim, NULL, NULL) != 0 ||
        pthread_create(&m->th, NULL, model_server_main, m) != 0) {
        close(sv[0]);
        close(sv[1]);
        return -1;
    }
    *driver_fd = sv[0];
    return 0;
}

/* After the driver closed its end: wait for the thread, close ours. */
static inline void model_server_stop(model_server_t *m)
{
    shutdown(m->fd, SHUT_RDWR);
    pthread_join(m->th, NULL);
    close(m->fd);
}

#endif

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * pa10ctl's Modbus gateway (docs/modbus.md has the register map).
 *
 * The gateway serves Modbus TCP or Modbus RTU through libmodbus beside the
 * session's cycle. Its threads (one listener and one per TCP master, or
 * one for the RTU line) never touch the arm: they exchange with the cycle
 * thread through a mailbox that the cycle only try-locks, once per cycle
 * (ctl_modbus_cycle). A master can therefore never delay the cycle.
 */
#ifndef PA10CTL_MODBUS_H
#define PA10CTL_MODBUS_H

#include <stdbool.h>
#include <stddef.h>

#include <pa10/config.h>
#include <pa10/pa10.h>

/* Most Modbus TCP masters connected at once; one more is closed at once. */
#define CTL_MB_MASTERS 8
/* How long a master's command waits for the cycle to take it (s): then exception 06. */
#define CTL_MB_COMMAND_WAIT 0.5

/* The session as the gateway sees it in one cycle (the cycle thread's view). */
typedef struct ctl_mb_host {
    pa10_t *arm;
    bool req_pending;   /* a multi-cycle request runs */
    pa10_op_t req_op;   /* which */
    bool streaming;     /* a `pa10ctl stream` plays */
    /*
     * Start reset, init, off or end as the same command from pa10ctl would
     * (joining the same request, superseding as reset/init/end do), without
     * ending the session when it is `end`. Returns 0 or a negative pa10_err.
     */
    int (*request)(void *ctx, pa10_op_t op);
    void *ctx;
} ctl_mb_host_t;

/* The gateway (opaque). */
typedef struct ctl_modbus ctl_modbus_t;

/* [modbus]: pa10ctl's section of the configuration (conf.c registers it). */
typedef struct ctl_modbus_settings {
    char listen[PA10_CONFIG_PATH_MAX]; /* modbus.listen, "" = no gateway */
    bool motion;                       /* modbus.motion */
    int unit;                          /* modbus.unit (1) */
} ctl_modbus_settings_t;

/*
 * Start the gateway the configuration asks for: m->listen
 * ("tcp://[ADDR]:PORT", no ADDR: loopback; "rtu:DEVICE?baud=N&parity=N|E|O&unit=N"),
 * m->motion, m->unit. `timeout` is the session's setpoint
 * timeout (s). Sets *gw to NULL when no gateway is configured. Returns 0,
 * or -1 with the reason in err. Allocates; blocks only to bind and open.
 */
int ctl_modbus_start(ctl_modbus_t **gw, const ctl_modbus_settings_t *m, double timeout,
                     char *err, size_t cap);

/*
 * Once per cycle, from the cycle thread, after pa10_cycle and the session's
 * request check: take the masters' command and setpoint, publish the
 * state. Never blocks (skips the exchange when a master holds the mailbox).
 * NULL gw: nothing.
 */
void ctl_modbus_cycle(ctl_modbus_t *gw, const ctl_mb_host_t *h);

/* Where it listens, for the session's log ("tcp 127.0.0.1:1502"). */
const char *ctl_modbus_where(const ctl_modbus_t *gw);

/* Stop every thread, close every connection, free. NULL: nothing. */
void ctl_modbus_stop(ctl_modbus_t *gw);

#endif

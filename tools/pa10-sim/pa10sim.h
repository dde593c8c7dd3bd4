/* pa10-sim: shared declarations of the daemon's files. */
#ifndef PA10SIM_H
#define PA10SIM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <pa10/pa10.h>
#include <pa10/sim.h>

/* The device side of one link: the model behind an ops table. */
typedef struct sim_devlink {
    pa10_sim_t *model;
    bool crc;  /* append the serial link's CRC-16 to every reply */
    bool open;
    int pending; /* bytes of reply waiting, 0 = none */
    uint8_t reply[PA10_LEN_MAX + 2];
} sim_devlink_t;

extern const pa10_transport_ops_t sim_devlink_ops;

void sim_devlink_init(sim_devlink_t *d, pa10_sim_t *model, bool crc);

#endif

/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Internal to libpa10 (not installed): the model's advance with the choice
 * of its way, so that tests/test_sim.c can hold the steady joint-by-joint
 * advance against the interleaved sub-steps it must equal bit for bit.
 */
#ifndef PA10_SIM_INTERNAL_H
#define PA10_SIM_INTERNAL_H

#include <stdbool.h>

#include <pa10/sim.h>

/*
 * pa10_sim_advance(s, dt) is pa10_sim_advance_way(s, dt, true, NULL): the
 * steady advance when it applies, the interleaved sub-steps otherwise.
 * With steady false only the interleaved sub-steps run. *took_steady
 * (when not NULL) says whether the steady advance ran.
 */
int pa10_sim_advance_way(pa10_sim_t *s, double dt, bool steady, bool *took_steady);

#endif

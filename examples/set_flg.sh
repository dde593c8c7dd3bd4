#!/bin/sh
# SPDX-License-Identifier: BSD-2-Clause
# The interrupt sequence of the original pa10vel component, with pa10ctl:
# raise the interrupt flag around a re-initialisation of an active arm.
#
#     set_flg(1);  usleep(1000);  off_pa10();  init_pa10();  on_pa10();
#     usleep(1000);  set_flg(0);
#
# Needs a running session with the arm on, e.g.:
#     pa10ctl init && pa10ctl on && sh examples/set_flg.sh
# The device comes from $PA10_DEVICE (default sim:); PA10CTL names the binary.
set -e
PA10CTL=${PA10CTL:-pa10ctl}

"$PA10CTL" flag 1   # set_flg(1): interrupt flag on, velocity control suspended
sleep 0.001         # usleep(1000)
"$PA10CTL" off      # off_pa10(): decelerate and hold
"$PA10CTL" init     # init_pa10(): reset, then the standby posture
"$PA10CTL" on       # on_pa10(): velocity control again
sleep 0.001         # usleep(1000)
"$PA10CTL" flag 0   # set_flg(0): interrupt flag off, fresh setpoints apply

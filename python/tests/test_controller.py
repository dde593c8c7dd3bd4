# SPDX-License-Identifier: BSD-2-Clause
"""A user-style test: a small P controller against the simulated cabinet.

It must reach its target, survive an injected alarm through reset, and
never make the limit checker act. The same controller with its gain's sign
flipped must fail that test.
"""
import numpy as np
import pytest

import pa10

TARGET = np.radians([20, -15, 0, 40, 0, 30, -60])


def p_controller(arm, gain, target=TARGET, seconds=12.0, alarm_at=2.0):
    """Drive to target with v = gain * error, within its own speed and accel budget."""
    t = pa10.joint_table(7)
    vmax, amax = 0.5 * t["max_speed"], 0.5 * t["max_accel"]
    dt = 1.0 / arm.rate
    arm.init()
    arm.on()
    v = np.zeros(7)
    survived = False
    for k in range(int(seconds * arm.rate)):
        if k == int(alarm_at * arm.rate):
            arm.sim.raise_alarm("E1", 0x09)  # e.g. a motor torque alarm
        want = np.clip(gain * (target - arm.angles), -vmax, vmax)
        v = v + np.clip(want - v, -amax * dt, amax * dt)
        try:
            arm.set_velocity(v)
            arm.cycle()
        except pa10.Error as e:
            assert e.name == "PA10_EFAULT" and arm.fault()["kind"] == "axis alarm"
            arm.reset()  # clears the alarm, holds here
            arm.on()
            v = np.zeros(7)
            survived = True
    return survived


def check_controller(arm, gain):
    survived = p_controller(arm, gain)
    assert survived, "the alarm was never seen"
    c = arm.limit_counters()
    clamps = sum(int(c[k].sum()) for k in c.dtype.names)
    assert clamps == 0, "the limit checker acted %d times" % clamps
    assert np.allclose(arm.angles, TARGET, atol=np.radians(0.5)), np.degrees(arm.angles)
    assert arm.state == "active"


def test_p_controller_reaches_target(arm):
    check_controller(arm, gain=3.0)


def test_flipped_gain_fails_the_same_test(arm):
    # it runs away from the target into the software limits
    with pytest.raises(AssertionError, match="the limit checker acted"):
        check_controller(arm, gain=-3.0)

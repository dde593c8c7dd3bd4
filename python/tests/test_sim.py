# SPDX-License-Identifier: BSD-2-Clause
"""The simulator fixture: injected faults and the cabinet's true state, in simulated time."""
import numpy as np
import pytest

import pa10


def test_true_state(active):
    st = active.sim.state()
    assert st.mode == "control"
    assert st.angle.shape == (7,) and st.angle.dtype == np.float64
    assert st.alarm.dtype == np.uint8 and st.servo_on.all()
    assert not st.link_cut and st.lost == 0
    assert st.switches == {"estop": False, "deadman": False, "teach": False, "limit": False}


def test_minutes_in_simulated_time(active):
    t0 = active.sim.time
    for _ in range(60):  # one simulated minute
        for _ in range(1000):
            active.set_velocity([0, 0, 0, 0, 0, 0, 0.1])
            active.cycle()
    assert active.sim.time - t0 == pytest.approx(60.0, abs=0.01)
    assert active.state == "active"


def test_estop(active):
    active.sim.estop()
    with pytest.raises(pa10.Error) as e:
        active.cycle(20)
    assert e.value.name == "PA10_EFAULT"
    assert active.fault()["kind"] == "emergency stop"
    assert active.sim.state().switches["estop"]
    active.sim.estop(False)
    active.reset()
    assert active.state == "hold"


def test_pinned_joint(active):
    active.sim.pin("W2")
    assert active.sim.state().pinned[6]
    with pytest.raises(pa10.Error):
        for _ in range(2000):
            active.set_velocity([0, 0, 0, 0, 0, 0, 0.5])
            active.cycle()
    assert abs(active.sim.angles[6]) < 1e-6
    assert active.state == "fault"
    assert active.fault()["kind"] == "axis alarm"


def test_cut_link(active):
    active.sim.cut_link()
    with pytest.raises(pa10.Error) as e:
        active.cycle(20)
    assert e.value.name == "PA10_EFAULT"
    assert active.fault()["kind"] == "link lost"
    active.cycle(20)  # FAULT keeps time: the cabinet's watchdog brakes
    st = active.sim.state()
    assert st.link_cut and st.lost > 0 and st.mode == "stop" and st.watchdog_trips == 1
    active.sim.cut_link(False)
    active.reset()
    assert active.state == "hold"


def test_lag_and_switch_errors(active):
    active.sim.set_lag("S1", 0.01)
    with pytest.raises(pa10.Error) as e:
        active.sim.set_lag(0, -1.0)
    assert e.value.name == "PA10_ERANGE"
    with pytest.raises(ValueError):
        active.sim.set_switch("door")
    with pytest.raises(ValueError):
        active.sim.pin("X9")
    active.sim.set_switch("teach", True)
    with pytest.raises(pa10.Error):
        active.cycle(20)
    assert active.fault()["kind"] == "teaching switch"


def test_no_sim_on_other_transports():
    # a wrapper keeps the model reachable
    with pa10.Arm("fault:sim:#drop=0") as a:
        assert a.sim is not None

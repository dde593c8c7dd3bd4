# SPDX-License-Identifier: BSD-2-Clause
"""pa10.Arm: one libpa10 handle (pa10_t) from Python."""
import numpy as np

from ._errors import Error, check
from ._pa10 import ffi, lib

AXES = lib.PA10_AXES
AXIS_NAMES = ("S1", "S2", "S3", "E1", "E2", "W1", "W2")
CLAMP_KINDS = ("nonfinite", "speed", "accel", "brake", "range", "count")
LIMIT_DTYPE = np.dtype([(k, np.uint32) for k in CLAMP_KINDS])

#: Option names of Arm(), by kind (pa10_options_t fields).
SCALAR_OPTIONS = (
    "rate", "force_rate", "pacing", "realtime", "reply_deadline", "missed_replies",
    "setpoint_timeout", "init_speed", "brake_dwell", "servo_on_dwell", "servo_off_dwell",
    "hold_gain", "hold_speed", "servo_off_word", "trailer_word", "axis_base", "node_host",
    "node_servo", "bit_rate",
)
VECTOR_OPTIONS = ("standby", "offset", "sign")

#: pa10_op_t values of the non-blocking requests, by name.
OPS = {
    "reset": lib.PA10_OP_RESET, "init": lib.PA10_OP_INIT, "off": lib.PA10_OP_OFF,
    "end": lib.PA10_OP_END, "move_to": lib.PA10_OP_MOVE_TO, "monitor": lib.PA10_OP_MONITOR,
}
OP_NAMES = {v: k for k, v in OPS.items()}
OP_NAMES[lib.PA10_OP_NONE] = "none"
OP_NAMES[lib.PA10_OP_BRAKE_RELEASE] = "brake_release"


def axis_index(axis):
    """An axis as 0..6 from an index or a name ("S1".."W2")."""
    if isinstance(axis, str):
        i = lib.pa10_joint_index(axis.encode())
        if i < 0:
            raise ValueError("unknown axis %r" % axis)
        return i
    i = int(axis)
    if not 0 <= i < AXES:
        raise ValueError("axis %d outside 0..6" % i)
    return i


def vec7(values, name):
    """Seven finite-or-not floats as a C double[7] (cffi array)."""
    a = np.asarray(values, dtype=np.float64).reshape(-1)
    if a.shape != (AXES,):
        raise ValueError("%s needs 7 values, got %d" % (name, a.size))
    return ffi.new("double[7]", a.tolist())


def arr7(cdata, dtype=np.float64):
    """A C array of 7 as a fresh NumPy array of shape (7,)."""
    return np.array([cdata[i] for i in range(AXES)], dtype=dtype)


class Feedback:
    """Everything the last cycle read (pa10_feedback_t), NumPy arrays of shape (7,)."""

    def __init__(self, fb):
        self.time_ns = int(fb.time_ns)
        self.time = self.time_ns * 1e-9
        self.cycle = int(fb.cycle)
        self.valid = bool(fb.valid)
        self.angle = arr7(fb.angle)
        self.speed = arr7(fb.speed)
        self.torque = arr7(fb.torque)
        self.status = arr7(fb.status, np.uint16)
        self.cpu_status = int(fb.cpu_status)
        self.command = arr7(fb.command)
        self.word = int(fb.word)

    def __repr__(self):
        return "Feedback(cycle=%d, angle=%s)" % (self.cycle, np.array2string(self.angle))


@ffi.def_extern()
def _pa10_py_cycle(arm, ctx):
    """After every cycle of a blocking call: feed the recorders; nonzero cancels."""
    self = ffi.from_handle(ctx)
    self._after_cycle()
    return 1 if self._cancel else 0


class Arm:
    """One PA10 arm through libpa10 (a context manager).

    ``Arm("sim:", rate=1000, standby=[...])``: options are the fields of
    pa10_options_t (SCALAR_OPTIONS, VECTOR_OPTIONS). On ``sim:`` the cabinet
    model is ``arm.sim`` (pa10.Sim), in simulated time by default. Every
    failing call raises pa10.Error. Leaving the ``with`` block ends the arm
    (servo off, brakes on) if it is still open, then closes the handle.
    """

    def __init__(self, uri="sim:", **options):
        self._h = ffi.new("pa10_t *")
        self._opts = ffi.new("pa10_options_t *")
        check(lib.pa10_options_default(self._opts), "pa10_options_default")
        for key, value in options.items():
            self._set_option(key, value)
        self.uri = uri
        self._recorders = []
        self._cancel = False
        self._setpoint = None
        self._self_handle = ffi.new_handle(self)
        check(lib.pa10_open_opts(self._h, uri.encode(), self._opts), "pa10_open_opts", self._h)
        lib.pa10_set_cycle_callback(self._h, lib._pa10_py_cycle, self._self_handle)
        from ._sim import Sim  # noqa: PLC0415 (import cycle)
        model = lib.pa10_sim_link_model(self._h)
        self.sim = Sim(model, self) if model != ffi.NULL else None

    def _set_option(self, key, value):
        if key in SCALAR_OPTIONS:
            setattr(self._opts, key, value)
        elif key in VECTOR_OPTIONS:
            a = np.asarray(value).reshape(-1)
            if a.shape != (AXES,):
                raise ValueError("option %s needs 7 values" % key)
            arr = getattr(self._opts, key)
            for i in range(AXES):
                arr[i] = int(a[i]) if key == "sign" else float(a[i])
        else:
            raise TypeError("unknown option %r (known: %s)"
                            % (key, ", ".join(SCALAR_OPTIONS + VECTOR_OPTIONS)))

    # ---- life cycle ---------------------------------------------------------

    def close(self):
        """pa10_close: release the link (end the arm first)."""
        if self._h is not None:
            lib.pa10_close(self._h)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        try:
            if self.state not in ("closed", "ended"):
                self._cancel = False
                lib.pa10_end(self._h)
        finally:
            self.close()
        return False

    def _call(self, name, *args):
        fn = getattr(lib, "pa10_" + name)
        self._setpoint = None
        return check(fn(self._h, *args), "pa10_" + name, self._h)

    # ---- service calls ------------------------------------------------------

    def reset(self):
        """Clear alarms, servo on, hold here (every state but closed → hold)."""
        self._call("reset")

    def init(self):
        """Reset, then move to the standby posture (→ hold)."""
        self._call("init")

    def move_here(self):
        """Hold the measured angles; drop any setpoint."""
        self._call("move_here")

    def on(self):
        """Start velocity control (hold, active → active)."""
        self._call("on")

    def off(self):
        """Decelerate within the limits and hold (blocks until stopped)."""
        self._call("off")

    def end(self):
        """Decelerate, brake, servo off, E, close the link (→ ended)."""
        self._call("end")

    def set_flg(self, flg):
        """The interrupt flag: 1 suspends velocity control; 0 or 2 resume."""
        check(lib.pa10_set_flg(self._h, int(flg)), "pa10_set_flg", self._h)

    @property
    def flag(self):
        """The interrupt flag, 0 or 1."""
        return int(lib.pa10_get_flg(self._h))

    def move_to(self, th):
        """Synchronised joint move to th (rad, 7 values) at the init speed."""
        self._call("move_to", vec7(th, "move_to"))

    def monitor(self):
        """Read-only session: servo off, brakes on, angles read (→ monitor)."""
        self._call("monitor")

    def brake_release(self, confirm):
        """DANGEROUS: brakes released (confirm must be BRAKE_RELEASE_CONFIRM)."""
        self._call("brake_release", int(confirm))

    def cancel_on_next_cycle(self, cancel=True):
        """Make the running (or next) blocking call stop with PA10_ECANCELED."""
        self._cancel = bool(cancel)

    # ---- the cycle ----------------------------------------------------------

    def set_velocity(self, vel):
        """The `vel` port: 7 joint velocities, rad/s (NaN: PA10_ENONFINITE)."""
        v = vec7(vel, "set_velocity")
        rc = lib.pa10_set_velocity(self._h, v)
        if rc < 0:
            self._setpoint = None
        check(rc, "pa10_set_velocity", self._h)
        self._setpoint = np.array(list(v), dtype=np.float64)

    def cycle(self, n=1):
        """n paced cycles (pa10_cycle); on sim: each advances simulated time by one period."""
        for _ in range(int(n)):
            rc = lib.pa10_cycle(self._h)
            self._after_cycle()
            check(rc, "pa10_cycle", self._h)

    def _after_cycle(self):
        for r in self._recorders:
            r.sample()

    # ---- non-blocking requests ----------------------------------------------

    def request(self, op, target=None):
        """Start a request ("reset", "init", "off", "end", "move_to", "monitor"); cycle() progresses it."""
        if op not in OPS:
            raise ValueError("unknown request %r (known: %s)" % (op, ", ".join(OPS)))
        arg = vec7(target, "move_to") if target is not None else ffi.NULL
        self._setpoint = None
        check(lib.pa10_request(self._h, OPS[op], arg), "pa10_request", self._h)

    def request_status(self):
        """1 in progress, 0 done; raises pa10.Error when the request failed."""
        return check(lib.pa10_request_status(self._h), "pa10_request_status", self._h)

    @property
    def request_op(self):
        """The request in progress ("none" when there is none)."""
        return OP_NAMES.get(int(lib.pa10_request_op(self._h)), "?")

    def run_request(self, op, target=None, max_cycles=1000000):
        """Start a request and cycle until it is done (what a user's own loop does)."""
        self.request(op, target)
        for _ in range(max_cycles):
            if self.request_status() == 0:
                return
            self.cycle()
        raise TimeoutError("%s not done after %d cycles" % (op, max_cycles))

    # ---- readback -----------------------------------------------------------

    @property
    def state(self):
        """The host state's name ("open", "hold", "active", "fault", ...)."""
        return ffi.string(lib.pa10_state_name(lib.pa10_get_state(self._h))).decode()

    def feedback(self):
        """Everything the last cycle read (pa10.Feedback)."""
        fb = ffi.new("pa10_feedback_t *")
        check(lib.pa10_get_feedback(self._h, fb), "pa10_get_feedback", self._h)
        return Feedback(fb)

    @property
    def angles(self):
        """Measured joint angles, rad, float64 (7,)."""
        th = ffi.new("double[7]")
        check(lib.pa10_get_angles(self._h, th), "pa10_get_angles", self._h)
        return arr7(th)

    @property
    def speeds(self):
        """Measured joint speeds, rad/s, float64 (7,)."""
        return self.feedback().speed

    @property
    def torques(self):
        """Measured motor torques, N·m, float64 (7,)."""
        return self.feedback().torque

    @property
    def status(self):
        """Axis status words of the last reply, uint16 (7,)."""
        return self.feedback().status

    @property
    def setpoint(self):
        """The velocity this program last wrote (float64 (7,)), None after a service call."""
        return None if self._setpoint is None else self._setpoint.copy()

    def link_stats(self):
        """Link statistics (pa10_link_stats_t) as a dict."""
        st = ffi.new("pa10_link_stats_t *")
        check(lib.pa10_get_link_stats(self._h, st), "pa10_get_link_stats", self._h)
        names = [f for f, _ in ffi.typeof("pa10_link_stats_t").fields]
        return {f: (float(getattr(st, f)) if f == "success_rate" else int(getattr(st, f)))
                for f in names}

    def limit_counters(self):
        """Limit checker counters: structured array (7,), one uint32 field per clamp kind."""
        c = ffi.new("pa10_limit_counters_t *")
        check(lib.pa10_get_limit_counters(self._h, c), "pa10_get_limit_counters", self._h)
        out = np.zeros(AXES, dtype=LIMIT_DTYPE)
        for i in range(AXES):
            for k, name in enumerate(CLAMP_KINDS):
                out[name][i] = c.n[i][k]
        return out

    def fault(self):
        """The fault that put the arm in FAULT: dict kind, axis, code, cycle."""
        f = ffi.new("pa10_fault_info_t *")
        check(lib.pa10_get_fault(self._h, f), "pa10_get_fault", self._h)
        kind = ffi.string(lib.pa10_fault_name(f.kind)).decode()
        return {"kind": kind, "axis": int(f.axis), "code": int(f.code), "cycle": int(f.cycle)}

    def joint_table(self):
        """The joint table in force: dict of float64 (7,) arrays (limits, speeds)."""
        o = ffi.new("pa10_options_t *")
        check(lib.pa10_get_options(self._h, o), "pa10_get_options", self._h)
        j = o.joints.joint
        keys = ("mech_limit", "servo_limit", "soft_limit", "max_speed", "max_accel")
        return {k: np.array([getattr(j[i], k) for i in range(AXES)]) for k in keys}

    @property
    def rate(self):
        """The cycle rate in force, Hz."""
        o = ffi.new("pa10_options_t *")
        check(lib.pa10_get_options(self._h, o), "pa10_get_options", self._h)
        return float(o.rate)

    @property
    def error_detail(self):
        """pa10_error_detail: a sentence about the last error (may be "")."""
        return ffi.string(lib.pa10_error_detail(self._h)).decode(errors="replace")

    @property
    def last_os_error(self):
        """The errno of the last PA10_EIO, 0 if none."""
        return int(lib.pa10_last_os_error(self._h))


__all__ = ["Arm", "Error", "Feedback", "AXES", "AXIS_NAMES", "CLAMP_KINDS", "OPS"]

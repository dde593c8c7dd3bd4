#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-2-Clause
"""Run a daemon and a host on the two ends of one SOCK_SEQPACKET socketpair.

usage: sockpair.py READY SIM_OUT SIM_ERR -- SIM-COMMAND... -- HOST-COMMAND...

For the integration tests (tests/it_pa10sim.sh) of the drivers that take an
already-open socket (?sock=N), on kernels without CAN or ARCNET: a
socketpair keeps one frame per read, as CAN_RAW and PF_PACKET do. Every
'{fd}' in a command becomes the number of that command's end. The daemon
starts first (its output to SIM_OUT and SIM_ERR); once it has written the
file READY the host runs, its output on ours. Then the daemon gets SIGTERM,
unless the host's closing its end ended it already. Both are ended on every
path (also when this script is stopped); prints sim_rc=N after the host's
output and exits with the host's status (99: the daemon never became ready).
"""
import os
import signal
import socket
import subprocess
import sys
import time


def on_term(signum, frame):
    raise SystemExit(128 + signum)


def spawn(cmd, end, **kw):
    argv = [a.replace("{fd}", str(end.fileno())) for a in cmd]
    return subprocess.Popen(argv, pass_fds=[end.fileno()], **kw)


def main():
    args = sys.argv[1:]
    if len(args) < 6 or args[3] != "--" or "--" not in args[4:]:
        sys.exit(__doc__)
    ready, sim_out, sim_err = args[:3]
    split = args.index("--", 4)
    sim_cmd, host_cmd = args[4:split], args[split + 1:]
    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGINT, on_term)
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    procs = []
    rc = 99
    try:
        with open(sim_out, "w") as out, open(sim_err, "w") as err:
            sim = spawn(sim_cmd, a, stdout=out, stderr=err)
        procs.append(sim)
        a.close()
        deadline = time.monotonic() + 10
        while not (os.path.exists(ready) and os.path.getsize(ready) > 0):
            if sim.poll() is not None or time.monotonic() > deadline:
                print("sim_rc=%s" % sim.poll())
                return 99
            time.sleep(0.01)
        host = spawn(host_cmd, b)
        procs.append(host)
        b.close()
        rc = host.wait(timeout=120)
        if sim.poll() is None:
            sim.send_signal(signal.SIGTERM)
        print("sim_rc=%d" % sim.wait(timeout=20), flush=True)
        return rc
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()


if __name__ == "__main__":
    sys.exit(main())

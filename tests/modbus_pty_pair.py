#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-2-Clause
"""A linked pair of pseudo-terminals for the Modbus RTU test (it_modbus.sh).

    modbus_pty_pair.py FILE

Opens two pseudo-terminals, writes their device names to FILE (one a line,
written to FILE.tmp and renamed, so a reader never sees half of it) and
copies every byte that one side's user writes to the other side, both ways,
until it gets SIGTERM. Like a null-modem cable between two serial ports.
"""
import os
import select
import signal
import sys
import tty


def main():
    out = sys.argv[1]
    ends = []
    for _ in range(2):
        master, slave = os.openpty()
        tty.setraw(slave)
        ends.append((master, slave, os.ttyname(slave)))
    with open(out + ".tmp", "w") as f:
        f.write("%s\n%s\n" % (ends[0][2], ends[1][2]))
    os.rename(out + ".tmp", out)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    a, b = ends[0][0], ends[1][0]
    peer = {a: b, b: a}
    while True:
        ready, _, _ = select.select([a, b], [], [], 1.0)
        for fd in ready:
            try:
                data = os.read(fd, 4096)
            except OSError:
                continue  # that side's device is not open at the moment
            if data:
                os.write(peer[fd], data)


if __name__ == "__main__":
    main()

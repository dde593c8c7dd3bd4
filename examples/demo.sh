#!/bin/sh
# SPDX-License-Identifier: BSD-2-Clause
# libpa10 quick-start: pa10ctl driving the built-in simulated PA10.
#
#   make demo            (runs: O=build sh examples/demo.sh)
#
# Every command is printed before it runs. The session that `init` starts
# lives in a private runtime directory and is ended on exit.
set -e
O=${O:-build}
PA10CTL=${PA10CTL:-$O/pa10ctl}
[ -x "$PA10CTL" ] || { echo "demo: $PA10CTL not built (run make)" >&2; exit 1; }

XDG_RUNTIME_DIR=$(mktemp -d "${TMPDIR:-/tmp}/pa10-demo.XXXXXX")
export XDG_RUNTIME_DIR
# The simulated cabinet brakes if no command comes for 6 ms; on a busy
# machine give it more slack (a real cabinet's watchdog is not negotiable).
PA10_DEVICE=${PA10_DEVICE:-'sim:?watchdog=50ms'}
export PA10_DEVICE
# On exit: `end`; if that fails, stop the session by the pid in its lock
# file. (Once its socket is removed with the directory, a session would
# also end the arm and exit by itself within a second.)
cleanup() {
    if ! "$PA10CTL" end >/dev/null 2>&1; then
        for f in "$XDG_RUNTIME_DIR"/pa10/*.lock; do
            [ -e "$f" ] || continue
            pid=$(cut -d' ' -f1 "$f")
            grep -qa pa10ctl "/proc/$pid/cmdline" 2>/dev/null && kill -TERM "$pid" 2>/dev/null
        done
    fi
    rm -rf "$XDG_RUNTIME_DIR"
}
trap cleanup EXIT

run() {
    echo "\$ pa10ctl $*"
    "$PA10CTL" "$@"
}

run init                      # start the session, reset, standby posture
run on                        # velocity control
echo '$ awk ... | pa10ctl stream - | tail -1   # 1 s: S1 +0.2 rad/s, W2 -0.3 rad/s'
awk 'BEGIN { for (i = 0; i < 1000; i++) print "0.2 0 0 0 0 0 -0.3" }' |
    "$PA10CTL" stream - | tail -n 1
run angles                    # rad, S1..W2
run --deg angles              # the same in degrees
run off                       # decelerate and hold
run --deg move-to 30 20 0 45 0 30 0
run --deg angles
run status
run end

# SPDX-License-Identifier: BSD-2-Clause
# Helpers shared by the integration scripts (bash; source it).

# it_reap DIR: end every pa10ctl or pa10-sim process whose command line or
# environment mentions DIR (the test's own temporary directory, e.g. in
# XDG_RUNTIME_DIR): SIGTERM (a session stops the arm as `end` would), then
# SIGKILL for whatever still runs 3 s later. Prints the pids it had to end.
# For the EXIT trap of every script that starts sessions or simulators, so
# that none outlives the test, whatever path the test took.
it_reap() {
    local dir=$1 p pid comm pids=() i
    for p in /proc/[0-9]*; do
        pid=${p#/proc/}
        comm=$(cat "$p/comm" 2>/dev/null) || continue
        case $comm in pa10ctl | pa10-sim) ;; *) continue ;; esac
        if tr '\0' '\n' <"$p/cmdline" 2>/dev/null | grep -qF -- "$dir" ||
            tr '\0' '\n' <"$p/environ" 2>/dev/null | grep -qF -- "$dir"; then
            pids+=("$pid")
        fi
    done
    [ ${#pids[@]} -eq 0 ] && return 0
    echo "it_reap: ending leftover process(es) ${pids[*]}" >&2
    kill -TERM "${pids[@]}" 2>/dev/null
    for i in $(seq 30); do
        kill -0 "${pids[@]}" 2>/dev/null || return 0
        sleep 0.1
    done
    kill -KILL "${pids[@]}" 2>/dev/null
    return 0
}

#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-2-Clause
# The benchmark's own instruments, checked before they measure anything
# (bench/run.sh runs this first and reports nothing if it fails):
#   - the allocation shim counts where it is loaded, writes nothing where it
#     is not, and reports probe=0 in a process whose malloc is not its own
#     (a small program built here with cc);
#   - the stall probe logs its gaps and its end, in both of its modes;
#   - bench/analyze.py gives the known answers on synthetic traces: stream
#     latency by the record codes, lateness and stalls on the cycle grid,
#     cyclictest's verbose output.
#
#   O=build bash bench/selftest.sh
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 1
O=${O:-build}
case $O in /*) OD=$O ;; *) OD=$root/$O ;; esac
B=$OD/bench
AN="python3 $root/bench/analyze.py"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/pa10-bench-selftest.XXXXXX") || exit 1
pp="" # a stall probe running (the self-test of the probe below)
trap '[ -n "$pp" ] && kill "$pp" 2>/dev/null; rm -rf "$tmp"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "selftest: FAIL - $1" >&2; }
expect() { # NAME GOT WANT
    if [ "$2" = "$3" ]; then ok; else bad "$1: got '$2', want '$3'"; fi
}
kv() { sed -n "s/^$2=//p" "$1" | head -1; }

# ---- the allocation shim
so=$B/alloc_shim.so
mkdir -p "$tmp/a1" "$tmp/a2" "$tmp/a3"
PA10_BENCH_ALLOC_DIR=$tmp/a1 LD_PRELOAD=$so "$OD/pa10ctl" --help >/dev/null
line=$(cat "$tmp"/a1/*.alloc 2>/dev/null)
expect "shim loaded into pa10ctl --help: one file" "$(ls "$tmp"/a1 | wc -l)" 1
case $line in
*probe=1\ allocs=[1-9]*) ok ;;
*) bad "shim in pa10ctl --help: probe=1 and allocations expected, got '$line'" ;;
esac
PA10_BENCH_ALLOC_DIR=$tmp/a2 "$OD/pa10ctl" --help >/dev/null
expect "without LD_PRELOAD no file" "$(ls "$tmp"/a2 | wc -l)" 0
# A program that exports a malloc of its own: the shim must say it cannot count there.
cat >"$tmp/own.c" <<'EOF'
#include <stdlib.h>
extern void *__libc_malloc(size_t n);
void *malloc(size_t n) { return __libc_malloc(n); }
int main(void) { free(malloc(8)); return 0; }
EOF
${CC:-cc} -rdynamic -o "$tmp/own" "$tmp/own.c" || bad "cannot build the negative probe"
PA10_BENCH_ALLOC_DIR=$tmp/a3 LD_PRELOAD=$so "$tmp/own"
case $(cat "$tmp"/a3/*.alloc 2>/dev/null) in
*probe=0*) ok ;;
*) bad "shim in a process with its own malloc: probe=0 expected" ;;
esac

# ---- the stall probe: both modes log and end as documented (threshold 0:
# every wake-up, every byte through the pty, is a "gap"), and an unknown
# mode is refused
for mode in "" pty; do
    "$B/stall_probe" 0 0 "$tmp/probe$mode" $mode 2>"$tmp/probe.err" &
    pp=$!
    for _ in $(seq 250); do # until it logged 10 gaps, 5 s at most
        [ "$(grep -c '^gap ' "$tmp/probe$mode")" -ge 10 ] && break
        sleep 0.02
    done
    kill -TERM $pp; wait $pp
    expect "stall_probe ${mode:-sleep}: exit 0 on SIGTERM" $? 0
    pp=""
    n=$(grep -c '^gap ' "$tmp/probe$mode")
    if [ "$n" -ge 10 ] && grep -q '^start ' "$tmp/probe$mode" && grep -q '^done [1-9]' "$tmp/probe$mode"; then
        ok
    else
        bad "stall_probe ${mode:-sleep}: start, >= 10 gaps and done expected (gaps: $n; $(head -c 200 "$tmp/probe.err"))"
    fi
done
"$B/stall_probe" 0 0 "$tmp/probex" nosuchmode 2>/dev/null
expect "stall_probe with an unknown mode: usage error" $? 2

# ---- analyze.py on synthetic data
python3 - "$tmp" <<'EOF'
import sys
d = sys.argv[1]
T = 1e-3
base = 1000.0

def cmd(e2, w2):
    b = bytearray(46)
    b[1] = 0x43
    for axis, v in ((4, e2), (6, w2)):
        v &= 0xFFFF
        b[6 + 6 * axis] = v >> 8
        b[7 + 6 * axis] = v & 0xFF
    return b.hex().upper()

# Stream latency: record k written at base + k ms, carried by the command
# of cycle k + 3 (sent at base + (k + 3) ms + 0.1 ms): latency 3.1 ms each.
AMP = 500
def tri(k):
    p = k % (4 * AMP)
    return p if p <= AMP else (2 * AMP - p if p <= 3 * AMP else p - 4 * AMP)
with open(f"{d}/w.log", "w") as w, open(f"{d}/lat.tr", "w") as t:
    w.write("offset_ns 0\n")
    for k in range(3000):
        w.write(f"{k} {tri(k)} {tri(k + AMP)} {int((base + k * T) * 1e9)}\n")
    for c in range(3003):
        k = c - 3
        code = (tri(k), tri(k + AMP)) if k >= 0 else (0, 0)
        t.write(f"({base + c * T + 0.1e-3:.6f}) > {cmd(*code)}\n")
        t.write(f"({base + c * T + 0.12e-3:.6f}) < 00430000\n")

# Lateness: sends on a 1 ms grid, 50 us after each slot, every tenth 250 us;
# one stall: slot 500's send 3.2 ms late (then the grid goes on).
with open(f"{d}/late.tr", "w") as t:
    for c in range(1000):
        if 501 <= c <= 503:
            continue
        late = 3.2e-3 if c == 500 else (250e-6 if c % 10 == 0 else 50e-6)
        t.write(f"({base + c * T + late:.6f}) > {cmd(0, 0)}\n")

# cyclictest -v: 1000 loops, latency 20 us, loop 100: 2500 us
with open(f"{d}/ct.out", "w") as f:
    f.write("# /dev/cpu_dma_latency set to 0us\n")
    for k in range(1000):
        f.write(f"       0:{k:8d}:{2500 if k == 100 else 20:8d}\n")
EOF
$AN latency "$tmp/lat.tr" "$tmp/w.log" >"$tmp/lat.kv"
expect "latency: every record matched" "$(kv "$tmp/lat.kv" matched)" 3000
expect "latency p50" "$(kv "$tmp/lat.kv" p50_ms)" 3.100
expect "latency p99" "$(kv "$tmp/lat.kv" p99_ms)" 3.100
$AN lateness "$tmp/late.tr" 1000 >"$tmp/late.kv"
expect "lateness p50 (50 us sends from 0)" "$(kv "$tmp/late.kv" p50_us)" 0.0
expect "lateness p99 (every tenth send 200 us later)" "$(kv "$tmp/late.kv" p99_us)" 200.0
expect "lateness stalls" "$(kv "$tmp/late.kv" stalls)" 1
expect "lateness longest gap" "$(kv "$tmp/late.kv" longest_gap_ms)" 4.150
expect "lateness max (the longest gap less a period)" "$(kv "$tmp/late.kv" max_us)" 3150.0
$AN cyclictest "$tmp/ct.out" 1000 >"$tmp/ct.kv"
expect "cyclictest samples" "$(kv "$tmp/ct.kv" samples)" 1000
expect "cyclictest p50" "$(kv "$tmp/ct.kv" p50_us)" 20.0
expect "cyclictest max" "$(kv "$tmp/ct.kv" max_us)" 2500.0
expect "cyclictest stalls" "$(kv "$tmp/ct.kv" stalls)" 1

echo "bench selftest: $pass passed, $fail failed"
[ "$fail" -eq 0 ]

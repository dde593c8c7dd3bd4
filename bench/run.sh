#!/usr/bin/env bash
# make bench: every benchmark of libpa10, one table (and the same as JSON).
# Each figure stands beside the baseline it is compared against, measured in
# the same run on the same machine. Nothing here passes or fails on a
# number: the numbers are reported (docs/performance.md has a real run).
#
#   O=build bash bench/run.sh [--json FILE]
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 1
O=${O:-build}
json=$O/bench/results.json
[ "${1:-}" = --json ] && json=$2

tmp=$(mktemp -d "${TMPDIR:-/tmp}/pa10-bench.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
rows=()

# row NAME VALUE UNIT BASELINE-NAME BASELINE-VALUE NOTE
row() { rows+=("$1|$2|$3|$4|$5|$6"); }

# Instructions per cycle by callgrind: N against 2N cycles of steady
# streaming (start-up cancels out), collected inside pa10_cycle (host and
# model) and inside the model's two entry points; host = cycle - model.
ir() { # MODE N FUNCTION -> instructions collected inside FUNCTION
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg" --toggle-collect="$3" \
        "$O/bench/bench_steady" "$1" "$2" >/dev/null 2>"$tmp/cg.err" || {
        echo "bench: callgrind failed:" >&2; cat "$tmp/cg.err" >&2; return 1; }
    sed -n 's/^summary: *//p' "$tmp/cg"
}
per_cycle() { # MODE FUNCTION...: instructions per cycle inside the functions
    local mode=$1 n=20000 a=0 b=0 f; shift
    for f in "$@"; do
        a=$((a + $(ir "$mode" $n "$f"))); b=$((b + $(ir "$mode" $((2 * n)) "$f")))
    done
    echo $(((b - a) / n))
}
bench_insn() {
    command -v valgrind >/dev/null || { echo "bench: valgrind missing (scripts/install-deps.sh test)" >&2; return 1; }
    local mode cyc model
    for mode in mid near; do
        cyc=$(per_cycle $mode pa10_cycle) || return 1
        model=$(per_cycle $mode pa10_sim_handle pa10_sim_advance) || return 1
        row "insn/cycle host ($mode)" $((cyc - model)) instr "host+model" "$cyc" "target < 2000; callgrind, 20k vs 40k cycles"
        row "insn/cycle model ($mode)" "$model" instr "host+model" "$cyc" "target < 2000"
    done
}

bench_alloc() {
    local out
    out=$("$O/bench/bench_steady" mid 100000) || { echo "bench: allocation count failed" >&2; return 1; }
    row "allocations/cycle library" "$(echo "$out" | awk '{print $4}')" allocs "-" "" "100k cycles of streaming on sim:, counted by a wrapped malloc"
}

bench_wall() {
    local out base cyc
    out=$("$O/bench/bench_cycle") || return 1
    base=$(echo "$out" | awk '/^baseline/ {print $3}')
    cyc=$(echo "$out" | awk '/^host cycle \(sim:\)/ {print $4}')
    row "wall ns/cycle (sim:, incl. model)" "$cyc" ns "codec alone" "$base" "bench_cycle"
}

status=0
for b in bench_insn bench_alloc bench_wall; do
    "$b" || { echo "bench: $b failed" >&2; status=1; }
done

printf '%-38s %12s %-7s %-14s %12s  %s\n' figure value unit baseline "base value" note
sep=""
echo "[" >"$json"
for r in "${rows[@]}"; do
    IFS='|' read -r name value unit bname bvalue note <<<"$r"
    printf '%-38s %12s %-7s %-14s %12s  %s\n' "$name" "$value" "$unit" "$bname" "$bvalue" "$note"
    printf '%s  {"figure": "%s", "value": %s, "unit": "%s", "baseline": "%s", "baseline_value": %s, "note": "%s"}' \
        "$sep" "$name" "${value:-null}" "$unit" "$bname" "${bvalue:-null}" "$note" >>"$json"
    sep=$',\n'
done
printf '\n]\n' >>"$json"
echo "bench: JSON in $json"
exit $status

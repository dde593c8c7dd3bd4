#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-2-Clause
# Mutation check harness. For every mutant of tests/mutation/mutants.txt:
# copy the source tree (src/ include/ tests/ Makefile) to a temporary
# directory, apply the mutant's transform to the COPY, build the named test
# there and run it: it must FAIL. The unmutated tree must build and pass
# every named test first. The working tree is never modified.
#
# usage: tests/mutation/mutate.sh [-k] [-t TABLE] [NAME...]
#   -k        keep the temporary directory (printed at the end)
#   -t TABLE  mutant table (default tests/mutation/mutants.txt)
#   NAME...   run only these mutants
# Environment: CC, CFLAGS (default -O2), MUTATION_TIMEOUT (s per test run, 600).
# Prints one line per mutant ("killed" / "SURVIVED"), then
# "mutation: N passed, M failed"; exits 1 if any mutant survived or the
# check could not be carried out.
set -u
# Build the copies independently of any make that runs this script.
unset MAKEFLAGS MFLAGS MAKELEVEL MAKEOVERRIDES
# A mutant may leave a variable unused: warnings must not stop its build.
export WERROR=0

root=$(cd "$(dirname "$0")/../.." && pwd)
table="$root/tests/mutation/mutants.txt"
keep=0
while getopts "kt:" opt; do
    case $opt in
    k) keep=1 ;;
    t) table=$OPTARG ;;
    *) echo "usage: $0 [-k] [-t TABLE] [NAME...]" >&2; exit 2 ;;
    esac
done
shift $((OPTIND - 1))
only=("$@")

timeout_s=${MUTATION_TIMEOUT:-600}
jobs=$(nproc 2>/dev/null || echo 2)
work=$(mktemp -d "${TMPDIR:-/tmp}/pa10-mutation.XXXXXX") || exit 1
if [ "$keep" = 1 ]; then
    trap 'echo "mutation: kept $work"' EXIT
else
    trap 'rm -rf "$work"' EXIT
fi

# Copy the tree to $1.
copy_tree() {
    mkdir -p "$1" && cp -R "$root/src" "$root/include" "$root/drivers" "$root/tests" "$root/Makefile" "$1/"
}

# Build test $2 in tree $1; log in $3. Returns make's status.
build_test() {
    (cd "$1" && make -j"$jobs" O=build CFLAGS="${CFLAGS:--O2}" "build/tests/$2") >"$3" 2>&1
}

# Run test $2 of tree $1; log in $3. Returns the test's status (124 on timeout).
run_test() {
    (cd "$1" && timeout "$timeout_s" "build/tests/$2") >"$3" 2>&1
}

# Delete the lines from "MUTATION-POINT: $2" to the next "END MUTATION-POINT" in $1.
apply_markers() {
    awk -v name="$2" '
        !skip && index($0, "MUTATION-POINT: " name " ") { skip = 1; found = 1; next }
        !skip && $0 ~ ("MUTATION-POINT: " name "[[:space:]]*\\*/[[:space:]]*$") { skip = 1; found = 1; next }
        skip && index($0, "END MUTATION-POINT") { skip = 0; next }
        !skip { print }
        END { exit found ? 0 : 3 }
    ' "$1" >"$1.mut" && mv "$1.mut" "$1"
}

# Apply transform ($3: kind, $4: argument) to file $2 of tree $1.
apply_transform() {
    local tree=$1 file=$1/$2 kind=$3 arg=$4
    [ -f "$file" ] || { echo "no such file: $2"; return 1; }
    cp "$file" "$work/before"
    case $kind in
    markers) apply_markers "$file" "$arg" || { echo "marker '$arg' not found"; return 1; } ;;
    sed) sed -E -i -e "$arg" "$file" || return 1 ;;
    patch) (cd "$tree" && patch -s -p1 <"$root/tests/mutation/$arg") || return 1 ;;
    *) echo "unknown transform '$kind'"; return 1 ;;
    esac
    if cmp -s "$file" "$work/before"; then
        echo "transform changed nothing"
        return 1
    fi
}

# Read the table.
names=() files=() tests=() kinds=() args=()
while read -r name file test kind arg; do
    case $name in '' | '#'*) continue ;; esac
    if [ "${#only[@]}" -gt 0 ]; then
        want=0
        for o in "${only[@]}"; do [ "$o" = "$name" ] && want=1; done
        [ "$want" = 1 ] || continue
    fi
    names+=("$name") files+=("$file") tests+=("$test") kinds+=("$kind") args+=("$arg")
done <"$table"
if [ "${#names[@]}" -eq 0 ]; then
    echo "mutation: no mutants selected"
    exit 1
fi

# The unmutated tree must pass every test the table names.
base=$work/base
copy_tree "$base" || exit 1
for t in $(printf '%s\n' "${tests[@]}" | sort -u); do
    if ! build_test "$base" "$t" "$work/base-build-$t.log"; then
        echo "mutation: unmutated build of $t failed:"
        tail -20 "$work/base-build-$t.log"
        exit 1
    fi
    if ! run_test "$base" "$t" "$work/base-run-$t.log"; then
        echo "mutation: unmutated $t fails, so no mutant can be judged:"
        tail -20 "$work/base-run-$t.log"
        exit 1
    fi
done

passed=0 failed=0
for k in "${!names[@]}"; do
    name=${names[$k]} file=${files[$k]} test=${tests[$k]}
    tree=$work/m-$name
    label="$name ($file, ${kinds[$k]} ${args[$k]} -> $test)"
    copy_tree "$tree" || exit 1
    if ! why=$(apply_transform "$tree" "$file" "${kinds[$k]}" "${args[$k]}"); then
        echo "mutant $label: ERROR: $why"
        failed=$((failed + 1))
        continue
    fi
    if ! build_test "$tree" "$test" "$work/m-$name-build.log"; then
        # A mutant that does not compile proves nothing about the test.
        echo "mutant $label: ERROR: does not build (see $work/m-$name-build.log)"
        [ "$keep" = 1 ] || tail -5 "$work/m-$name-build.log"
        failed=$((failed + 1))
        continue
    fi
    run_test "$tree" "$test" "$work/m-$name-run.log"
    rc=$?
    if [ "$rc" -ne 0 ]; then
        echo "mutant $label: killed (exit $rc)"
        passed=$((passed + 1))
    else
        echo "mutant $label: SURVIVED"
        failed=$((failed + 1))
    fi
    [ "$keep" = 1 ] || rm -rf "$tree"
done
echo "mutation: $passed passed, $failed failed"
[ "$failed" -eq 0 ]

#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-2-Clause
# Integration test of the build itself: what make hands to the programs it
# runs, and what a plain `make` says when a build dependency is missing.
#
#   O=build bash tests/it_build.sh
#
# Prints one line per check and "build: N passed, M failed".
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 1
MAKE=${MAKE:-make}
CC=${CC:-cc}

tmp=$(mktemp -d "${TMPDIR:-/tmp}/pa10-build.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; }

# 1. make exports nothing of its own into the recipes' environment: this
# script runs from `make integration`, so whatever the Makefile exports
# (a multi-line pkg-config file once) would be in our environment now.
if [ -z "${PC_FILE+set}" ]; then ok "no PC_FILE in a recipe's environment"; else bad "PC_FILE exported to recipes"; fi
multi=$(env -0 | tr '\0\n' '\n\001' | grep -c $'\001' || true)
if [ "$multi" -eq 0 ]; then ok "no multi-line variable in the environment"; else
    bad "$multi multi-line variable(s) in the environment: $(env -0 | tr '\0\n' '\n\001' | grep $'\001' | cut -d= -f1 | tr '\n' ' ')"; fi
# The same seen from a recipe of a make started here.
printf 'include Makefile\nprint-env:\n\t@env\n' > "$tmp/env.mk"
if "$MAKE" --no-print-directory -s -f "$tmp/env.mk" O="$tmp/o" print-env 2>/dev/null | grep -q '^PC_FILE='; then
    bad "a recipe sees PC_FILE"; else ok "a recipe sees no PC_FILE"; fi

# 2. a missing inih is named before the compiler's error: a compiler that
# cannot find <ini.h> (and only that header).
cat > "$tmp/cc-no-inih" <<SH
#!/bin/sh
for a in "\$@"; do [ "\$a" = - ] && { grep -q 'ini\.h' && exit 1; }; done
for a in "\$@"; do case "\$a" in *config.c) echo 'config.c: fatal error: ini.h: No such file or directory' >&2; exit 1;; esac; done
exec $CC "\$@"
SH
chmod +x "$tmp/cc-no-inih"
out=$("$MAKE" --no-print-directory O="$tmp/o" CC="$tmp/cc-no-inih" lib 2>&1)
first=$(printf '%s\n' "$out" | grep -n 'libinih-dev' | head -1 | cut -d: -f1)
err=$(printf '%s\n' "$out" | grep -n 'fatal error' | head -1 | cut -d: -f1)
if [ -n "$first" ] && { [ -z "$err" ] || [ "$first" -lt "$err" ]; }; then
    ok "a missing inih names libinih-dev before the compiler's error"
else
    bad "no libinih-dev hint before the error:"; printf '%s\n' "$out" | head -5
fi
out=$("$MAKE" --no-print-directory -n O="$tmp/o" lib 2>&1)
if printf '%s\n' "$out" | grep -q 'libinih-dev'; then bad "hint printed with inih present"; else ok "no hint when inih is present"; fi

# 3. the licence: a LICENSE file, and every source file names it in its first lines.
if grep -q 'BSD 2-Clause License' LICENSE 2>/dev/null; then ok "LICENSE holds the BSD 2-Clause text"; else bad "no LICENSE"; fi
missing=$(git ls-files 2>/dev/null | grep -E '\.(c|h|sh|py|1|3)$|(^|/)Makefile$' | grep -v '^tests/corpus/' |
    while read -r f; do head -n 3 "$f" | grep -q 'SPDX-License-Identifier: BSD-2-Clause' || echo "$f"; done)
if [ -z "$missing" ]; then ok "every source file names its licence in its first lines"; else
    bad "no SPDX line in: $(echo $missing | head -c 300)"; fi

echo "build: $pass passed, $fail failed"
[ "$fail" -eq 0 ]

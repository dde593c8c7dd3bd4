#!/bin/sh
# SPDX-License-Identifier: BSD-2-Clause
# Create (or update) the Python virtual environment the tests use, with the
# PyPI packages listed in scripts/requirements-test.txt. Debian's python3-*
# modules are never used: the python3 on PATH may not be Debian's.
#
#   scripts/venv.sh [DIR]     default DIR: build/venv; prints nothing when up to date
#
# Then run DIR/bin/python. Needs python3 with its venv module (Debian:
# python3-venv, installed by scripts/install-deps.sh).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
dir=${1:-build/venv}
req="$here/requirements-test.txt"
stamp="$dir/.requirements"

if [ -x "$dir/bin/python" ] && [ -f "$stamp" ] && cmp -s "$req" "$stamp"; then
    exit 0
fi
echo "venv: creating $dir from $(command -v python3)"
python3 -m venv "$dir"
"$dir/bin/python" -m pip install -q --disable-pip-version-check -r "$req"
cp "$req" "$stamp"

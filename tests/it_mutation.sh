#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-2-Clause
# Integration test: the mutation check. Every safety mechanism listed in
# tests/mutation/mutants.txt is removed in turn from a temporary copy of the
# tree, and the test named for it must fail there (and pass on the
# unmutated copy). See tests/mutation/mutate.sh. The build directory $O is
# not touched: the copies build in their own temporary directories.
set -u
here=$(cd "$(dirname "$0")" && pwd)
exec bash "$here/mutation/mutate.sh" "$@"

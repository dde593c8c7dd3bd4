#!/bin/sh
# Install the Debian packages libpa10 needs to build and test.
#
#   scripts/install-deps.sh              install every missing package
#   scripts/install-deps.sh --if-missing the same, silent when nothing is missing
#   scripts/install-deps.sh --list       print the package list
#
# Needs root (or sudo) only when something is missing. Python packages come
# from PyPI into a virtual environment: scripts/venv.sh.
set -eu

PACKAGES="build-essential pkg-config libcmocka-dev libinih-dev gcc-arm-none-eabi
libnewlib-arm-none-eabi valgrind man-db groff-base python3 python3-venv
libmodbus-dev mbpoll"

case "${1:-}" in
--list) echo $PACKAGES; exit 0 ;;
esac

missing=""
for p in $PACKAGES; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' ||
        missing="$missing $p"
done
[ -z "$missing" ] && exit 0

echo "install-deps: installing:$missing"
if [ "$(id -u)" -eq 0 ]; then
    SUDO=""
elif command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
else
    echo "install-deps: not root and no sudo; install these packages:$missing" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing

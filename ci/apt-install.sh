#!/usr/bin/env bash
# Install Debian packages non-interactively, as root or through `sudo -n`:
#     bash ci/apt-install.sh PACKAGE... [apt-get install options]
# Tries the install first and updates the package lists only if that fails. Exits
# non-zero, with a one-line reason on stderr, when there is no apt-get, no root and no
# sudo, or the install fails; the calling script decides whether that is fatal.
# Installs run one at a time (ci/apt-lock.sh).
set -euo pipefail
. "$(dirname "$0")/apt-lock.sh"

if ! command -v apt-get >/dev/null 2>&1; then
    echo "apt-install: no apt-get on this machine" >&2
    exit 1
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO="sudo -n"; else
        echo "apt-install: not root and no sudo" >&2
        exit 1
    fi
fi
export DEBIAN_FRONTEND=noninteractive
# 9>&-: no process apt starts keeps the install lock (ci/apt-lock.sh) open.
if ! $SUDO apt-get install -y -q "$@" 9>&-; then
    $SUDO apt-get update -q 9>&- && $SUDO apt-get install -y -q "$@" 9>&- || {
        echo "apt-install: apt-get install $* failed" >&2
        exit 1
    }
fi

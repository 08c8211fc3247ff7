#!/usr/bin/env bash
# Install the reference DEM codes the cross-code verification runs: Debian's `yade`
# (YADE 2023.02a) and `liggghts` (LIGGGHTS-PUBLIC 3.8.0, with Open MPI's `mpirun`).
# Idempotent and non-interactive: does nothing when both executables are on PATH.
# Exit status non-zero when they cannot be installed; callers decide whether that is
# fatal (under CI it is: the cross-code tests then fail, they are never skipped).
set -euo pipefail
. "$(dirname "$0")/apt-lock.sh"

missing=()
command -v yade >/dev/null 2>&1 || missing+=(yade)
command -v liggghts >/dev/null 2>&1 || missing+=(liggghts)
if [ ${#missing[@]} -eq 0 ]; then
    echo "install-references: yade and liggghts present, nothing to do"
    exit 0
fi
echo "install-references: installing ${missing[*]} from Debian (about two minutes)"
bash "$(dirname "$0")/apt-install.sh" "${missing[@]}" || {
    echo "install-references: ${missing[*]} missing and could not be installed" >&2
    exit 1
}
command -v yade >/dev/null && command -v liggghts >/dev/null || {
    echo "install-references: installed, but yade or liggghts is still not on PATH" >&2
    exit 1
}
echo "install-references: done ($(command -v yade), $(command -v liggghts))"

#!/usr/bin/env bash
# Make sure the machine has at least one font, so the PNG plots (src/plot) have text.
# Installs fonts-dejavu-core only when fc-list (fontconfig) shows no font; idempotent and
# non-interactive. Without fontconfig the check is on the font directories instead.
# Not fatal: without fonts the PNGs still render, without text, and the tests pass.
set -euo pipefail
. "$(dirname "$0")/apt-lock.sh"

have_fonts() {
    if command -v fc-list >/dev/null 2>&1; then
        [ -n "$(fc-list 2>/dev/null | head -n 1)" ]
    else
        find /usr/share/fonts /usr/local/share/fonts -type f \
            \( -name '*.ttf' -o -name '*.otf' -o -name '*.ttc' \) 2>/dev/null | grep -q .
    fi
}

if have_fonts; then
    echo "install-fonts: fonts present, nothing to do"
    exit 0
fi
echo "install-fonts: no font found, installing fonts-dejavu-core"
bash "$(dirname "$0")/apt-install.sh" --no-install-recommends fonts-dejavu-core || {
    echo "install-fonts: could not install fonts-dejavu-core; PNG plots will have no text" >&2
    exit 0
}

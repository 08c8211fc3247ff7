#!/usr/bin/env bash
# Open an HTML report in headless Chromium and save a screenshot:
#     bash ci/screenshot-report.sh REPORT.html OUT.png [WIDTH HEIGHT]
# Installs Debian's chromium when it is absent (through ci/apt-install.sh). Exit status
# non-zero, with a one-line reason, when Chromium cannot be installed or the screenshot
# is not written.
set -euo pipefail
. "$(dirname "$0")/apt-lock.sh"

html=${1:?usage: screenshot-report.sh REPORT.html OUT.png [WIDTH HEIGHT]}
png=${2:?usage: screenshot-report.sh REPORT.html OUT.png [WIDTH HEIGHT]}
width=${3:-1280}
height=${4:-4000}
[ -f "$html" ] || { echo "screenshot-report: no file $html" >&2; exit 1; }
browser=""
for b in chromium chromium-browser google-chrome; do
    if command -v "$b" >/dev/null 2>&1; then browser=$b; break; fi
done
if [ -z "$browser" ]; then
    echo "screenshot-report: installing chromium from Debian"
    bash "$(dirname "$0")/apt-install.sh" chromium || {
        echo "screenshot-report: chromium missing and could not be installed" >&2
        exit 1
    }
    browser=chromium
fi
url="file://$(cd "$(dirname "$html")" && pwd)/$(basename "$html")"
out="$(cd "$(dirname "$png")" && pwd)/$(basename "$png")"
rm -f "$out"
# --no-sandbox: CI containers run as root, where Chromium's sandbox refuses to start.
"$browser" --headless --no-sandbox --disable-gpu --hide-scrollbars \
    --window-size="$width,$height" --screenshot="$out" "$url" >/dev/null 2>&1 9>&- || true
[ -s "$out" ] || { echo "screenshot-report: $browser wrote no screenshot of $url" >&2; exit 1; }
echo "screenshot-report: $out"

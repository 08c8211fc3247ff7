#!/bin/sh
# Effect of hydrate mass scaling (hydrate.density_scale) on peak q, E50 and run time
# (issue 6): runs PRESET (default hydrate-dist-sh20-small) with each factor at the
# inertial number I (default 1e-3), one thread each, and prints a table.
#
#   benchmarks/density-scaling.sh [PRESET] [I] [FACTORS...]
#   benchmarks/density-scaling.sh hydrate-dist-sh20-small 1e-3 1 10 100
#
# Figures, not a test. Output in target/density-scaling/.
set -eu
cd "$(dirname "$0")/.."
preset=${1:-hydrate-dist-sh20-small}
inertial=${2:-1e-3}
shift 2 2>/dev/null || shift $#
factors=${*:-1 10 100}
cargo build --release --quiet
out=target/density-scaling
mkdir -p "$out"
printf '| density_scale | peak q (MPa) | E50 (MPa) | steps | wall (s) |\n|---|---|---|---|---|\n'
for s in $factors; do
    scene="$out/$preset-x$s.toml"
    ./target/release/hydem scene show "$preset" |
        sed -e "s/^density_scale = .*/density_scale = $s/" \
            -e "s/^inertial_number = .*/inertial_number = $inertial/" \
            -e "s/^name = \"$preset\"/name = \"$preset-x$s\"/" > "$scene"
    ./target/release/hydem run "$scene" -q -j 1 -o "$out/$preset-x$s"
    j="$out/$preset-x$s/summary.json"
    val() { sed -n "s/^ *\"$1\": \([-0-9.e+]*\),*$/\1/p" "$j" | head -1; }
    awk -v s="$s" -v q="$(val peak_q)" -v e="$(val e50)" -v n="$(val steps)" -v w="$(val wall_time_s)" \
        'BEGIN { printf "| %s | %.3f | %.1f | %d | %.0f |\n", s, q / 1e6, e / 1e6, n, w }'
done

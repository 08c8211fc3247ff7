#!/usr/bin/env bash
# The powered cross-code comparison (docs/compare.md, "Cost model"): the hydrate-free
# cross-code scenes at the size of the -small presets (dense-1mpa-xc, loose-1mpa-xc:
# D 6 x H 12 mm, about 1,020 and 800 grains), REPLICAS independent specimens (seeds) run
# by hydem, YADE and LIGGGHTS, every check paired per specimen. Far longer than CI can
# afford (about 13 minutes of two cores per replica); finished runs in OUT are reused, so
# an interrupted run resumes where it stopped, and a larger REPLICAS adds specimens.
#     benchmarks/compare-powered.sh [OUT] [REPLICAS] [JOBS]
set -euo pipefail
out="${1:-compare-powered}"
replicas="${2:-10}"
jobs="${3:-2}"
cd "$(dirname "$0")/.."
bash ci/install-references.sh
cargo build --release --bin hydem
exec ./target/release/hydem compare dense-1mpa-xc loose-1mpa-xc --codes rust,yade,liggghts \
    --replicas "$replicas" -j "$jobs" -o "$out"

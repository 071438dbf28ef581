#!/usr/bin/env bash
# Times `cobble synth` for a 7-channel bag-craft trial of 1 h and 10 h and shows that peak memory
# does not grow with the duration (blocks with continuous noise). Needs GNU time.
# Usage: benches/synth.sh [FORMAT]   (parquet by default; csv or mcap also work)
set -euo pipefail
cd "$(dirname "$0")/.."
ext="${1:-parquet}"
work="${TMPDIR:-/tmp}/cobble-synth-bench"
mkdir -p "$work"
cargo build --release --quiet
for hours in 1 10; do
  /usr/bin/time -f "%e %M" -o "$work/time" target/release/cobble synth \
    --craft trials/crafts/ses35_bag.toml --duration-s $((hours * 3600)) --seed 1 \
    --out "$work/synth_${hours}h.$ext" 2>/dev/null
  read -r wall rss < "$work/time"
  size=$(du -m "$work/synth_${hours}h.$ext" | cut -f1)
  echo "${hours} h, 7 channels, $ext: ${wall} s wall, peak RSS $((rss / 1024)) MB, file ${size} MB"
done

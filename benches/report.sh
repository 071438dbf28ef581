#!/usr/bin/env bash
# Times `cobble report` over 200 synthetic trials (7 channels, 120 s at 100 Hz each; bag and
# panel craft, speeds 30-50 kn, Hs 0.1-0.5 m) with --jobs 2, without --fit. Target: under 60 s.
# The trials are made once by `cobble synth` and kept in $TMPDIR/cobble-report-bench.
# Needs GNU time. Usage: benches/report.sh [N_TRIALS]
set -euo pipefail
cd "$(dirname "$0")/.."
n="${1:-200}"
work="${TMPDIR:-/tmp}/cobble-report-bench"
mkdir -p "$work/logs"
cargo build --release --quiet
cobble=$PWD/target/release/cobble
manifest="$work/trials_$n.toml"
if [ ! -f "$manifest" ]; then
  echo "making $n trials in $work/logs ..."
  {
    echo '[defaults]'
    echo 'prefilter = { order = 4, cutoff_hz = 40.0 }'
  } > "$manifest.tmp"
  for i in $(seq 1 "$n"); do
    craft=ses35_bag; seal=bag
    if [ $((i % 2)) -eq 0 ]; then craft=ses35_panel; seal=panel; fi
    speed=$((30 + i % 21))
    hs=$(awk -v i="$i" 'BEGIN { printf "%.2f", 0.1 + 0.4 * ((i * 37) % 100) / 100 }')
    log="$work/logs/t$i.parquet"
    [ -f "$log" ] || "$cobble" synth --craft "trials/crafts/$craft.toml" --speed-kn "$speed" \
      --hs "$hs" --seed "$i" --duration-s 120 --name "t$i" --out "$log" 2>/dev/null
    printf '\n[[trial]]\nname = "t%d"\npath = "logs/t%d.parquet"\ncraft = "%s"\ncraft_file = "%s"\nseal_type = "%s"\nspeed_kn = %d\nhs_m = %s\n' \
      "$i" "$i" "$craft" "$PWD/trials/crafts/$craft.toml" "$seal" "$speed" "$hs" >> "$manifest.tmp"
  done
  mv "$manifest.tmp" "$manifest"
fi
rm -rf "$work/report"
/usr/bin/time -f "%e %M" -o "$work/time" "$cobble" report "$manifest" --out "$work/report" \
  --jobs 2 2>/dev/null
read -r wall rss < "$work/time"
size=$(du -sm "$work/report" | cut -f1)
echo "report over $n trials (7 channels, 120 s), --jobs 2: ${wall} s wall, peak RSS $((rss / 1024)) MB, report ${size} MB"

#!/bin/sh
# Benchmarks of the nonlinear time-domain model (issue 12), whole runs of the release binary:
#   1. a 120 s record of the bag craft (N = 24 acoustic modes) at 100 Hz: target < 1 s;
#   2. `synth --engine nonlinear` of 10 h: peak RSS target < 100 MB (streamed);
#   3. a limit-cycle sweep of 20 values: target < 30 s.
# Usage: benches/time_domain.sh [HOURS]   (HOURS for step 2, default 10)
set -eu
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/cobble
hours=${1:-10}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
timed() { # label, command...: wall time and peak RSS
    label=$1
    shift
    /usr/bin/time -f "%e %M" -o "$out/t" "$@" >/dev/null 2>&1
    read -r wall rss <"$out/t"
    echo "$label: ${wall} s, peak RSS $((rss / 1024)) MB"
}
timed "simulate --time-domain, bag, 120 s" \
    $bin simulate --time-domain --craft trials/crafts/ses35_bag.toml --duration-s 120 --out "$out/a.csv"
timed "synth --engine nonlinear, bag, ${hours} h" \
    $bin synth --engine nonlinear --craft trials/crafts/ses35_bag.toml \
    --duration-s $((hours * 3600)) --out "$out/b.parquet"
timed "limit-cycles, panel, 20 values" \
    $bin limit-cycles --craft trials/crafts/ses35_panel.toml --speed-kn 0 \
    --sweep fans.0.dq_dp=-0.015:0.03:20 --out "$out/lc"

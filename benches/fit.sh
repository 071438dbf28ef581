#!/usr/bin/env bash
# Times a 4-parameter rtf fit of one 120 s trial with three starts, the misfit-aware intervals
# included (issue 13 target: under 30 s; 12 s on 2 cores in session 17),
# on the bundled calibration trial cal_bag_03, and the same fit with the psd objective and H_s.
# Needs GNU time. Usage: benches/fit.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
out="${TMPDIR:-/tmp}/cobble-fit-bench"
mkdir -p "$out"
run() {
  local label=$1
  shift
  /usr/bin/time -f "%e %M" -o "$out/time" target/release/cobble fit "$@" --out "$out" 2>"$out/log"
  read -r wall rss < "$out/time"
  echo "$label: ${wall} s wall, peak RSS $((rss / 1024)) MB; $(tail -1 "$out/log")"
}
run "rtf, 4 parameters, 3 starts" trials/trials.toml#cal_bag_03 --craft trials/crafts/ses35_bag.toml \
  --free bag.dvc_dpc,bag.dvb_dpc,seals.stern.mean_gap,mass.pitch_inertia --starts 3
run "psd, 4 parameters + Hs, 3 starts" trials/trials.toml#cal_bag_03 --craft trials/crafts/ses35_bag.toml \
  --objective psd --free sea.hs,bag.dvc_dpc,bag.dvb_dpc,seals.stern.mean_gap,mass.pitch_inertia --starts 3

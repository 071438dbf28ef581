#!/usr/bin/env bash
# Regenerates the bundled synthetic trials and trials/trials.toml with `cobble synth`.
# Every log is made by cobble from a model (the frequency-domain one, or the nonlinear time-domain
# one for the zero-speed trials) and the simulated recording chain (see
# trials/README.md); the same cobble version gives the same bytes.
# Usage: trials/make_trials.sh   (from anywhere; builds cobble in release mode)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
cobble=target/release/cobble
dir=trials
manifest=$dir/trials.toml.tmp
cat > "$manifest" <<'TOML'
# The bundled trial manifest (made by trials/make_trials.sh). Paths are relative to this file.
# Every log here is SYNTHETIC: made by cobble from its models (frequency domain; the nonlinear time
# domain for the zero-speed trials, truth.engine) and a simulation of the recording chain,
# standing in for the thesis's 1993 recordings, which are not public.

[defaults]
prefilter = { order = 4, cutoff_hz = 40.0 }

[[trial]]
name = "demo_two_mode"
path = "demo_two_mode.csv"
craft = "demo"
seal_type = "bag"
speed_kn = 45.0
heading_deg = 0.0
notes = "synthetic two-resonance signal-processing demonstration (trials/make_demo.py), not a model run"
TOML

# synth NAME CRAFT SEED SPEED HS TP P0_MMWC NOTES [k=v ...]   (engine=nonlinear: the time domain)
synth() {
  local name=$1 craft=$2 seed=$3 speed=$4 hs=$5 tp=$6 p0=$7 notes=$8
  shift 8
  local sets=() engine=linear
  for s in "$@"; do
    if [ "${s%%=*}" = engine ]; then engine=${s#*=}; else sets+=("$s"); fi
  done
  local args=()
  for s in "${sets[@]}"; do args+=(--set "$s"); done
  "$cobble" synth --craft "$dir/crafts/$craft.toml" --speed-kn "$speed" --hs "$hs" --tp "$tp" \
    --seed "$seed" --duration-s 120 --name "$name" --engine "$engine" "${args[@]}" \
    --out "$dir/logs/$name.parquet"
  local seal=bag
  [ "$craft" = ses35_panel ] && seal=panel
  {
    echo
    echo "[[trial]]"
    echo "name = \"$name\""
    echo "path = \"logs/$name.parquet\""
    echo "craft = \"$craft\""
    echo "craft_file = \"crafts/$craft.toml\""
    echo "seal_type = \"$seal\""
    echo "speed_kn = $speed"
    echo "heading_deg = 0.0"
    echo "hs_m = $hs"
    echo "p0_mmwc = $p0"
    echo "notes = \"$notes\""
    echo "[trial.truth]"
    echo "seed = $seed"
    echo "speed_kn = $speed"
    echo "hs = $hs"
    echo "tp = $tp"
    echo "engine = \"$engine\""
    for s in "${sets[@]}"; do echo "\"${s%%=*}\" = ${s#*=}"; done
  } >> "$manifest"
}

mkdir -p "$dir/logs"
# Chapter 2 (Steen 1993): figures 2.3–2.13, 2.14–2.17, 2.18–2.25, 2.26–2.28.
synth bag_45kn ses35_bag 1 45 0.35 2.7 470 "bag craft, 45 kn head seas (thesis figures 2.3-2.13)"
synth bag_0kn_calm ses35_bag 2 0 0 2.7 500 "bag craft, zero speed, calm water, fans at maximum on the rising (stall) side of their curve: a self-excited heave/uniform-pressure limit cycle (nonlinear time-domain model) and seal flutter (figures 2.14-2.17)" cushion.p0=4903.325 fans.0.dq_dp=0.005 engine=nonlinear
synth panel_45kn ses35_panel 3 45 0.2 2.0 500 "panel craft, 45 kn head seas (thesis figures 2.18-2.25)"
synth panel_0kn_calm ses35_panel 4 0 0 2.0 500 "panel craft, zero speed, calm water, fans at maximum on the rising (stall) side of their curve: a self-excited heave/uniform-pressure limit cycle (nonlinear time-domain model), leakage under the bow seal only (figures 2.26-2.28)" synth.flutter_area_rms.0=0 fans.0.dq_dp=0.011 engine=nonlinear

# Calibration set: 10 trials per craft, speeds 30-50 kn, Hs 0.1-0.5 m, parameters varied
# around the reference values; the truth is in each entry's [trial.truth].
i=0
while read -r speed hs tp dvc gap bowa inertia; do
  i=$((i + 1))
  synth "cal_bag_$(printf %02d $i)" ses35_bag $((100 + i)) "$speed" "$hs" "$tp" 470 "calibration set, bag craft" \
    bag.dvc_dpc="$dvc" seals.stern.mean_gap="$gap" seals.bow.constant_area="$bowa" mass.pitch_inertia="$inertia"
done <<'ROWS'
30 0.10 1.6 7.109e-4 0.030 0.00 10.7e6
33 0.20 2.0 6.2e-4 0.025 0.10 9.5e6
36 0.30 2.4 8.0e-4 0.035 0.05 11.8e6
39 0.40 2.8 5.8e-4 0.040 0.20 10.0e6
42 0.50 3.2 7.6e-4 0.020 0.15 12.0e6
45 0.15 1.8 6.6e-4 0.045 0.25 9.2e6
47 0.25 2.2 8.4e-4 0.030 0.00 11.0e6
49 0.35 2.6 7.0e-4 0.028 0.30 10.4e6
50 0.45 3.0 6.0e-4 0.038 0.12 11.4e6
44 0.30 2.7 7.4e-4 0.033 0.08 9.8e6
ROWS
i=0
while read -r speed hs tp gap bowa inertia dq; do
  i=$((i + 1))
  synth "cal_panel_$(printf %02d $i)" ses35_panel $((200 + i)) "$speed" "$hs" "$tp" 500 "calibration set, panel craft" \
    seals.stern.mean_gap="$gap" seals.bow.constant_area="$bowa" mass.pitch_inertia="$inertia" fans.0.dq_dp="$dq"
done <<'ROWS'
30 0.10 1.6 -0.10 0.00 10.7e6 -1.427603e-2
33 0.20 2.0 -0.08 0.10 9.5e6 -1.2e-2
36 0.30 2.4 -0.12 0.05 11.8e6 -1.6e-2
39 0.40 2.8 -0.06 0.20 10.0e6 -1.3e-2
42 0.50 3.2 -0.14 0.15 12.0e6 -1.5e-2
45 0.15 1.8 -0.09 0.25 9.2e6 -1.1e-2
47 0.25 2.2 -0.11 0.00 11.0e6 -1.7e-2
49 0.35 2.6 -0.07 0.30 10.4e6 -1.4e-2
50 0.45 3.0 -0.13 0.12 11.4e6 -1.25e-2
44 0.30 2.7 -0.10 0.08 9.8e6 -1.55e-2
ROWS
mv "$manifest" "$dir/trials.toml"
echo "wrote $(grep -c '^\[\[trial\]\]' "$dir/trials.toml") manifest entries to $dir/trials.toml"

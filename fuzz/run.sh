#!/usr/bin/env bash
# Runs every cargo-fuzz target for SECONDS each (default 60), seeded from the committed
# fixtures, with libFuzzer's limits: 2 GiB RSS, 10 s per input. A crash, a leak of the limits or
# a panic stops with a non-zero exit and leaves the input in fuzz/artifacts/TARGET/; turn it into
# a regression test (tests/formats/hostile.rs or tests/formats/mutants.rs) before fixing it.
#
# Built with -O: debug assertions and overflow checks in cobble only (fuzz/Cargo.toml), not in
# the dependencies.
#
# Needs cargo-fuzz (`cargo install cargo-fuzz --locked`). It runs on the stable toolchain:
# `--sanitizer none` (the readers are safe Rust; the coverage instrumentation needs no nightly
# flag), so no `+nightly` is needed.
#
#   fuzz/run.sh replay   # what .ci/run does: build every target, run each seed once
#   fuzz/run.sh ci       # a fixed budget (seed 1, a run count per target)
#   fuzz/run.sh 60       # 60 s per target
#   fuzz/run.sh 3600     # an hour per target
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-ci}"
root="$(pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
seed() { # seed TARGET FILE...
  mkdir -p "$work/seeds/$1"
  cp "${@:2}" "$work/seeds/$1/"
}
# small seeds made from the fixtures (large ones slow every execution down)
head -c 4000 tests/data/trial_reference.csv > "$work/ref_head.csv"
head -n 40 trials/demo_two_mode.csv > "$work/demo_head.csv"
seed csv "$work/ref_head.csv" "$work/demo_head.csv" tests/data/welch_input.csv
seed parquet tests/data/pq_*.parquet tests/data/pyarrow_trial.parquet
seed mcap tests/data/py_*.mcap
seed manifest trials/trials.toml
seed craft trials/crafts/*.toml
seed tdms tests/data/daq/raw_daqmx.tdms tests/data/daq/bad_dtype.tdms
seed mdf tests/data/daq/bad_mdf_conversion.mf4 tests/data/daq/asammdf_transposed.mf4
# structured seeds (tests/fixtures/structured_seeds.py): scale chains, block chains, DZ blocks,
# many channels, unsorted groups, the inputs random mutation never builds
seed tdms tests/data/fuzz/*.tdms
seed mdf tests/data/fuzz/*.mf4
# small TDMS seeds: the first 3 kB of each layout (the reader reports the cut, and the fuzzer
# grows them)
for f in tests/data/daq/nptdms_segmented.tdms tests/data/daq/raw_interleaved.tdms tests/data/daq/raw_incremental.tdms tests/data/daq/raw_bigendian.tdms; do
  head -c 3000 "$f" > "$work/$(basename "$f")"
  seed tdms "$work/$(basename "$f")"
done
cargo fuzz build -O --sanitizer none
declare -A runs=([csv]=200000 [parquet]=60000 [mcap]=150000 [manifest]=150000 [craft]=40000 [tdms]=150000 [mdf]=100000)
summary=()
for t in csv parquet mcap manifest craft tdms mdf; do
  mkdir -p "$work/corpus/$t"
  log="$work/$t.log"
  if [ "$secs" = replay ]; then
    # every seed once and nothing new: the same inputs in every build, so the result does
    # not depend on the build's coverage map
    budget=(-runs=0)
  elif [ "$secs" = ci ]; then
    # a fixed, reproducible budget: seed 1 and a run count per target (about 30-60 s each on
    # 2 cores), so that what passes here passes in CI
    budget=(-seed=1 -runs="${runs[$t]}")
  else
    budget=(-max_total_time="$secs")
  fi
  if ! cargo fuzz run -O --sanitizer none "$t" "$work/corpus/$t" "$work/seeds/$t" -- \
      "${budget[@]}" -rss_limit_mb=2048 -timeout=10 -max_len=65536 \
      -print_final_stats=1 >"$log" 2>&1; then
    tail -40 "$log"
    echo "fuzz target $t failed; the input is in fuzz/artifacts/$t/" >&2
    exit 1
  fi
  execs=$(grep -m1 'stat::number_of_executed_units' "$log" | awk '{print $2}')
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | awk '{print $2}')
  summary+=("$t: ${execs:-?} executions ($secs), coverage ${cov:-?} edges, no crash")
done
printf '%s\n' "${summary[@]}"

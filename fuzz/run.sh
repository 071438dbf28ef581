#!/usr/bin/env bash
# Runs every cargo-fuzz target for SECONDS each (default 60), seeded from the committed
# fixtures, with libFuzzer's limits: 2 GiB RSS, 10 s per input. A crash, a leak of the limits or
# a panic stops with a non-zero exit and leaves the input in fuzz/artifacts/TARGET/; turn it into
# a regression test (tests/hostile.rs or tests/mutants.rs) before fixing it.
#
# Needs cargo-fuzz (`cargo install cargo-fuzz --locked`). It runs on the stable toolchain:
# `--sanitizer none` (the readers are safe Rust; the coverage instrumentation needs no nightly
# flag), so no `+nightly` is needed.
#
#   fuzz/run.sh          # 60 s per target, as .ci/run does
#   fuzz/run.sh 3600     # an hour per target
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-60}"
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
cargo fuzz build --sanitizer none
summary=()
for t in csv parquet mcap manifest craft; do
  mkdir -p "$work/corpus/$t"
  log="$work/$t.log"
  if ! cargo fuzz run --sanitizer none "$t" "$work/corpus/$t" "$work/seeds/$t" -- \
      -max_total_time="$secs" -rss_limit_mb=2048 -timeout=10 -max_len=65536 \
      -print_final_stats=1 >"$log" 2>&1; then
    tail -40 "$log"
    echo "fuzz target $t failed; the input is in fuzz/artifacts/$t/" >&2
    exit 1
  fi
  execs=$(grep -m1 'stat::number_of_executed_units' "$log" | awk '{print $2}')
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | awk '{print $2}')
  summary+=("$t: ${execs:-?} executions in ${secs} s, coverage ${cov:-?} edges, no crash")
done
printf '%s\n' "${summary[@]}"

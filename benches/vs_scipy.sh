#!/usr/bin/env bash
# Times the whole job "read a 7-channel 10-hour Parquet log, compute all auto/cross spectra and
# coherence (nperseg 512, 50 % overlap, Hann), write the tidy CSV" with cobble and with
# pyarrow + scipy.signal, side by side on this machine, and prints the ratio and peak memory.
# Needs: python3 with numpy, scipy, pyarrow (tests/fixtures/requirements.txt); GNU time.
# Usage: benches/vs_scipy.sh [HOURS]   (default 10)
set -euo pipefail
cd "$(dirname "$0")/.."
hours="${1:-10}"
work="${TMPDIR:-/tmp}/cobble-vs-scipy"
mkdir -p "$work"
log="$work/trial_${hours}h.parquet"
if [ ! -f "$log" ]; then
  python3 - "$log" "$hours" <<'PY'
import sys
import numpy as np, pyarrow as pa, pyarrow.parquet as pq
out, hours = sys.argv[1], float(sys.argv[2])
n = int(hours * 3600 * 100)
rng = np.random.default_rng(1)
cols = {"time_s": np.arange(n) / 100.0}
for name in ["acc_bow", "acc_cg", "acc_stern", "p_fwd", "p_mid", "p_aft", "p_bag"]:
    cols[f"{name} [Pa]"] = rng.standard_normal(n)
pq.write_table(pa.table(cols), out, compression="zstd", row_group_size=1 << 20)
PY
fi
rows=$(python3 -c "import pyarrow.parquet as pq,sys; print(pq.ParquetFile(sys.argv[1]).metadata.num_rows)" "$log")
input_f64_mb=$(python3 -c "print(round($rows * 8 * 8 / 1e6, 1))")
cargo build --release --quiet
measure() { # label, command...
  local label="$1"; shift
  /usr/bin/time -f "%e %M" -o "$work/$label.time" "$@" >/dev/null
  read -r wall rss_kb < "$work/$label.time"
  echo "$label $wall $rss_kb"
}
read -r _ c_wall c_rss < <(measure cobble target/release/cobble spectra "$log" --out "$work/cobble.csv")
read -r _ p_wall p_rss < <(measure scipy python3 benches/vs_scipy.py "$log" "$work/scipy.csv")
python3 - "$c_wall" "$c_rss" "$p_wall" "$p_rss" "$input_f64_mb" "$rows" <<'PY'
import sys
cw, cr, pw, pr, inp, rows = map(float, sys.argv[1:])
print(f"rows {int(rows)} (7 channels + time), input as f64: {inp:.1f} MB")
print(f"cobble      {cw:8.2f} s   peak RSS {cr/1024:8.1f} MB ({cr/1024/inp:.2f} x input)")
print(f"scipy       {pw:8.2f} s   peak RSS {pr/1024:8.1f} MB")
print(f"speed-up    {pw/cw:8.1f} x   (target >= 10 x; memory target <= 1.5 x input)")
PY

#!/usr/bin/env bash
# Constant memory whatever the log's length: times `cobble spectra`, `cobble info` and
# `cobble report` (a one-entry manifest; the report reads the log twice) on 7-channel
# Parquet logs of 1 h, 10 h and HOURS h (100 Hz, zstd, row groups of 2^20 rows as vs_scipy.sh
# writes them) and prints wall time, peak RSS, the RSS ratio (target: within 1.2 x of the 1 h
# run and below 64 MB) and the marginal time per hour from 1 to 10 h and from 10 to HOURS h
# (target: linear, the two within 10 %).
# Needs: python3 with numpy and pyarrow (tests/fixtures/requirements.txt); GNU time; about 2.2 GB
# of disk per 100 h.
# Usage: benches/stream_memory.sh [HOURS]   (default 100)
set -euo pipefail
cd "$(dirname "$0")/.."
hours="${1:-100}"
work="${TMPDIR:-/tmp}/cobble-stream"
mkdir -p "$work"
make_log() { # hours -> path
  local h="$1" log="$work/trial_${1}h.parquet"
  if [ ! -f "$log" ]; then
    python3 - "$log" "$h" <<'PY'
import sys
import numpy as np, pyarrow as pa, pyarrow.parquet as pq
out, hours = sys.argv[1], float(sys.argv[2])
n = int(hours * 3600 * 100)
rng = np.random.default_rng(1)
names = ["acc_bow", "acc_cg", "acc_stern", "p_fwd", "p_mid", "p_aft", "p_bag"]
schema = pa.schema([("time_s", pa.float64())] + [(f"{c} [Pa]", pa.float64()) for c in names])
with pq.ParquetWriter(out, schema, compression="zstd") as w:
    step = 1 << 20
    for start in range(0, n, step):
        m = min(step, n - start)
        cols = {"time_s": (start + np.arange(m)) / 100.0}
        for c in names:
            cols[f"{c} [Pa]"] = rng.standard_normal(m)
        w.write_table(pa.table(cols, schema=schema), row_group_size=step)
PY
  fi
  echo "$log"
}
cargo build --release --quiet
measure() { # label, command... -> "wall rss_kb"
  local label="$1"; shift
  /usr/bin/time -f "%e %M" -o "$work/$label.time" "$@" >/dev/null 2>&1
  cat "$work/$label.time"
}
for h in 1 10 "$hours"; do make_log "$h" >/dev/null; done
results=()
for cmd in spectra info report; do
  for h in 1 10 "$hours"; do
    log="$work/trial_${h}h.parquet"
    if [ "$cmd" = spectra ]; then
      r=$(measure "${cmd}_$h" target/release/cobble spectra "$log" --out "$work/spectra_$h.csv")
    elif [ "$cmd" = info ]; then
      r=$(measure "${cmd}_$h" target/release/cobble info "$log")
    else
      printf '[[trial]]\nname = "trial_%sh"\npath = "trial_%sh.parquet"\n' "$h" "$h" >"$work/trials_$h.toml"
      rm -rf "$work/report_$h"
      r=$(measure "${cmd}_$h" target/release/cobble report "$work/trials_$h.toml" --out "$work/report_$h")
    fi
    results+=("$cmd $h $r")
  done
done
python3 - "$hours" "${results[@]}" <<'PY'
import sys
hours = float(sys.argv[1])
rows = [r.split() for r in sys.argv[2:]]
by = {(c, float(h)): (float(w), float(k) / 1024) for c, h, w, k in rows}
for cmd in ["spectra", "info", "report"]:
    (w1, m1), (w10, m10), (wn, mn) = by[(cmd, 1.0)], by[(cmd, 10.0)], by[(cmd, hours)]
    a, b = (w10 - w1) / 9, (wn - w10) / (hours - 10)
    print(f"{cmd:8s} 1 h {w1:6.2f} s {m1:5.1f} MB | 10 h {w10:6.2f} s {m10:5.1f} MB | "
          f"{hours:g} h {wn:7.2f} s {mn:5.1f} MB | RSS {hours:g} h / 1 h {mn / m1:.2f} "
          f"(target <= 1.2, < 64 MB) | s per hour 1-10 h {a:.4f}, 10-{hours:g} h {b:.4f} "
          f"({b / a:.2f} x; target 0.9-1.1)")
PY

#!/usr/bin/env bash
# The TDMS and MDF4 readers in constant memory and linear time whatever a file's structure
# (issue 34): `cobble info` on
#   - a TDMS file of ONE segment holding one f64 channel of 1 M, 10 M and 100 M values (the
#     layout of an ordinary nptdms `write_segment`: the reader must not read the segment whole);
#   - an MDF4 file of 1 M, 10 M and 100 M two-byte records in ##DZ blocks of 4 MiB (deflate, as
#     asammdf splits its data blocks),
# printing wall time, peak RSS (GNU time), the RSS ratio to the 1 M file (target: within 1.2 x
# and below 64 MB), the time per value and the marginal time per value from the size before
# (target: linear, within 1.5 x across sizes; the 1 M run is mostly process start-up).
# Needs python3 (standard library only), GNU time and about 1 GB of disk.
# Usage: benches/binary_readers.sh [MILLIONS]   (the largest size, default 100)
set -euo pipefail
cd "$(dirname "$0")/.."
big="${1:-100}"
work="${TMPDIR:-/tmp}/cobble-binary-readers"
mkdir -p "$work"
make() { # kind millions -> path
  local kind="$1" m="$2" out="$work/${1}_${2}M.${1/mdf/mf4}"
  [ -f "$out" ] || python3 - "$kind" "$m" "$out" <<'PY'
import array, math, struct, sys, zlib
kind, millions, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
n = millions * 1_000_000
piece = 1 << 20
if kind == "tdms":
    def s(x):
        b = x.encode()
        return struct.pack("<I", len(b)) + b
    meta = struct.pack("<I", 2) + s("/'g'") + struct.pack("<II", 0xFFFFFFFF, 0)
    meta += s("/'g'/'p_aft'") + struct.pack("<IIIQ", 20, 10, 1, n)
    meta += struct.pack("<I", 1) + s("wf_increment") + struct.pack("<Id", 10, 0.01)
    with open(out, "wb") as f:
        f.write(b"TDSm" + struct.pack("<IIQQ", 0b1110, 4713, len(meta) + 8 * n, len(meta)) + meta)
        base = array.array("d", (math.sin(0.01 * i) for i in range(piece)))
        for start in range(0, n, piece):
            f.write(base[: min(piece, n - start)].tobytes())
else:
    blocks = bytearray()
    def block(at, ident, links, data):
        pad = (-at) % 8
        b = bytes(pad) + b"##" + ident + bytes(4) + struct.pack("<QQ", 24 + 8 * len(links) + len(data), len(links))
        return at + pad, b + struct.pack(f"<{len(links)}Q", *links) + data
    ident = bytearray(64)
    ident[0:8], ident[8:16], ident[16:24] = b"MDF     ", b"4.10    ", b"bench   "
    ident[28:30] = struct.pack("<H", 410)
    per = 2 << 20  # records per DZ block: 4 MiB of two-byte records
    rec = array.array("h", ((i * 7) % 2000 - 1000 for i in range(per))).tobytes()
    packed = zlib.compress(rec, 6)
    with open(out, "wb") as f:
        f.write(bytes(ident))
        _, hd = block(64, b"HD", [0] * 6, bytes(32))
        f.write(hd)
        at = 64 + len(hd)
        dz = []
        left = n
        while left > 0:
            m = min(per, left)
            data = packed if m == per else zlib.compress(rec[: 2 * m], 6)
            pos, b = block(at, b"DZ", [], b"DT" + struct.pack("<BBIQQ", 0, 0, 0, 2 * m, len(data)) + data)
            f.write(b); dz.append(pos); at += len(b); left -= m
        dl_data = struct.pack("<B3xIQ", 1, len(dz), 2 * per)
        pos_dl, b = block(at, b"DL", [0] + dz, dl_data); f.write(b); at += len(b)
        name = b"p_aft\0"
        pos_tx, b = block(at, b"TX", [], name); f.write(b); at += len(b)
        cn_data = struct.pack("<BBBBIIII", 0, 0, 2, 0, 0, 16, 0, 0) + bytes(52)
        pos_cn, b = block(at, b"CN", [0, 0, pos_tx, 0, 0, 0, 0, 0], cn_data); f.write(b); at += len(b)
        pos_cg, b = block(at, b"CG", [0, pos_cn, 0, 0, 0, 0], struct.pack("<QQ8xII", 0, n, 2, 0)); f.write(b); at += len(b)
        pos_dg, b = block(at, b"DG", [0, pos_cg, pos_dl, 0], bytes(8)); f.write(b); at += len(b)
        f.seek(64 + 24)
        f.write(struct.pack("<Q", pos_dg))
PY
  echo "$out"
}
cargo build --release --quiet
printf '%-5s %8s %8s %10s %9s %12s %12s\n' format values wall_s rss_MB rss_ratio ns_per_value marginal_ns
for kind in tdms mdf; do
  rss1=""; prev_wall=0; prev_m=0
  for m in 1 10 "$big"; do
    log=$(make "$kind" "$m")
    /usr/bin/time -f "%e %M" -o "$work/t" target/release/cobble info "$log" --fs 100 >"$work/out" 2>&1 \
      || { cat "$work/out"; exit 1; }
    grep -q "samples    ${m}000000 at" "$work/out" || { cat "$work/out"; exit 1; }
    read -r wall rss <"$work/t"
    rss1="${rss1:-$rss}"
    ns=$(python3 -c "print(f'{$wall * 1e9 / ($m * 1e6):.2f}')")
    marginal=$(python3 -c "print(f'{($wall - $prev_wall) * 1e9 / (($m - $prev_m) * 1e6):.2f}')")
    printf '%-5s %7sM %8s %10.1f %9.2f %12s %12s\n' "$kind" "$m" "$wall" "$(echo "$rss / 1024" | bc -l)" \
      "$(echo "$rss / $rss1" | bc -l)" "$ns" "$marginal"
    prev_wall="$wall"; prev_m="$m"
  done
done

#!/usr/bin/env bash
# Benchmark, not a test: what a tracker latency of 0, 50, 100 and 200 ms costs a linked run in
# real time through `needlesteer rig --latency`, with and without `--tracker-latency` (the
# prediction forward). Each configuration runs the same rig trials; the rig's summary gives the
# true targeting error. The seven configurations of one trial run side by side, each on its own
# port. Prints a Markdown table (docs/link.md, "Latency").
# Usage: scripts/bench-link-latency.sh [SCENARIO=clinician-varying-speed] [TRIALS=3] [OUT=target/bench-link-latency]
set -euo pipefail
cd "$(dirname "$0")/.."
SCENARIO=${1:-clinician-varying-speed}
TRIALS=${2:-3}
OUT=${3:-target/bench-link-latency}
BIN=${NEEDLESTEER_BIN:-target/release/needlesteer}
[ -x "$BIN" ] || cargo build --release
mkdir -p "$OUT"
rm -f "$OUT"/*.json
CONFIGS="0:0 0.05:0 0.05:1 0.1:0 0.1:1 0.2:0 0.2:1"
for trial in $(seq 0 $((TRIALS - 1))); do
  port=19100
  pids=()
  for c in $CONFIGS; do
    lat=${c%%:*}
    comp=${c##*:}
    port=$((port + 1))
    tag="lat${lat}-comp${comp}-trial${trial}"
    "$BIN" rig --scenario "$SCENARIO" --port "$port" --latency "$lat" --trial "$trial" --once --json \
      > "$OUT/rig-$tag.json" 2> /dev/null &
    sleep 0.3
    comp_flag=()
    [ "$comp" = 1 ] && comp_flag=(--tracker-latency "$lat")
    "$BIN" headless --scenario "$SCENARIO" --tracker "igtl://127.0.0.1:$port" --json "${comp_flag[@]}" \
      > "$OUT/headless-$tag.json" 2> /dev/null &
    pids+=($!)
  done
  for p in "${pids[@]}"; do wait "$p" || true; done
  sleep 1
done
python3 - "$OUT" "$SCENARIO" "$TRIALS" <<'PY'
import glob, json, os, statistics, sys
out, scenario, trials = sys.argv[1], sys.argv[2], int(sys.argv[3])
rows = {}
for f in glob.glob(os.path.join(out, "rig-*.json")):
    tag = os.path.basename(f)[4:-5]
    lat, comp, _ = tag.split("-")
    try:
        rig = json.loads(open(f).read().strip().splitlines()[-1])
        head = json.loads(open(os.path.join(out, f"headless-{tag}.json")).read())
    except Exception:
        continue
    rows.setdefault((float(lat[3:]), comp == "comp1"), []).append((rig, head))
print(f"linked through the rig: {scenario}, trials 0..{trials - 1} (true error from the rig)\n")
print("| latency | compensated | runs | mean |e| at the end, mm | max |e|, mm | rotations (mean) |")
print("|---:|:---:|---:|---:|---:|---:|")
for (lat, comp), rs in sorted(rows.items()):
    errs = [abs(r["target_error_mm"]) for r, _ in rs]
    rots = [h["rotations"] for _, h in rs]
    print(f"| {lat*1e3:.0f} ms | {'yes' if comp else 'no'} | {len(rs)} | {statistics.mean(errs):.3f} | {max(errs):.3f} | {statistics.mean(rots):.2f} |")
PY

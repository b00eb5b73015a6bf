#!/usr/bin/env bash
# Benchmark, not a test: an hour of linked sessions in real time (a linked session cannot be sped
# up), mostly at rest with a few insertions, through `needlesteer rig` on loopback:
#   1. rig + headless (--save a recording), 2. rig + the app under Xvfb (its session folder).
# Prints resident memory once a minute and, at the end, the growth after the first 5 minutes and
# the recordings' sizes (docs/link.md, "Long linked runs").
# Usage: scripts/soak-linked.sh [SECONDS=3600] [OUT_DIR=target/soak-linked]
set -euo pipefail
cd "$(dirname "$0")/.."
DURATION=${1:-3600}
OUT=${2:-target/soak-linked}
BIN=${NEEDLESTEER_BIN:-target/release/needlesteer}
[ -x "$BIN" ] || cargo build --release
mkdir -p "$OUT"
rm -rf "$OUT"/*

# paper-set1, allowed to last the hour; insertions of 15 s at 2 mm/s every quarter of the run.
"$BIN" scenarios --show paper-set1 \
  | sed -e "s/^max_time = .*/max_time = $((DURATION + 600)).0/" > "$OUT/soak.toml"
grep -q '^max_time' "$OUT/soak.toml" \
  || sed -i "/^\[insertion\]/a max_time = $((DURATION + 600)).0" "$OUT/soak.toml"
Q=$((DURATION / 4))
PROFILE="0:0,$Q:2,$((Q + 15)):0,$((2 * Q)):2,$((2 * Q + 15)):0,$((3 * Q)):2,$((3 * Q + 15)):0,$((DURATION - 25)):2"

rss_kb() { awk '/^VmRSS/ {print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }

"$BIN" rig --scenario "$OUT/soak.toml" --port 18971 --json > "$OUT/rig-headless.json" 2> "$OUT/rig-headless.err" &
RIG1=$!
"$BIN" rig --scenario "$OUT/soak.toml" --port 18972 --json > "$OUT/rig-app.json" 2> "$OUT/rig-app.err" &
RIG2=$!
sleep 1
"$BIN" headless --scenario "$OUT/soak.toml" --tracker igtl://127.0.0.1:18971 \
  --speed-profile "$PROFILE" --save "$OUT/headless.rrd" --json > "$OUT/headless.json" 2> "$OUT/headless.err" &
HEADLESS=$!

Xvfb :57 -screen 0 1280x800x24 -nolisten tcp > /dev/null 2>&1 &
XVFB=$!
sleep 1
DISPLAY=:57 "$BIN" --scenario "$OUT/soak.toml" --tracker igtl://127.0.0.1:18972 \
  --sessions-dir "$OUT/sessions" --fps-report --exit-after "$DURATION" > "$OUT/app.out" 2> "$OUT/app.err" &
APP=$!
trap 'kill $HEADLESS $APP $RIG1 $RIG2 $XVFB 2>/dev/null || true' EXIT

echo "minute,headless_rss_kb,app_rss_kb,headless_rrd_bytes,app_sessions_bytes" > "$OUT/memory.csv"
start=$(date +%s)
pressed=0
while [ $(( $(date +%s) - start )) -lt "$DURATION" ]; do
  el=$(( $(date +%s) - start ))
  # A clinician's insertion in the app: hold the up arrow for 15 s at each quarter.
  q=$(( el / Q ))
  if [ "$q" -ge 1 ] && [ "$q" -le 3 ] && [ "$pressed" -lt "$q" ]; then
    pressed=$q
    (DISPLAY=:57 xdotool search --name needlesteer windowfocus --sync keydown Up sleep 15 keyup Up \
      > /dev/null 2>&1 || true) &
  fi
  if [ $(( el % 60 )) -eq 0 ]; then
    echo "$(( el / 60 )),$(rss_kb $HEADLESS),$(rss_kb $APP),$(stat -c %s "$OUT/headless.rrd" 2>/dev/null || echo 0),$(du -sb "$OUT/sessions" 2>/dev/null | cut -f1 || echo 0)" \
      | tee -a "$OUT/memory.csv"
  fi
  sleep 1
done
kill -INT $HEADLESS 2>/dev/null || true
wait $APP 2>/dev/null || true
wait $HEADLESS 2>/dev/null || true
sleep 1
python3 - "$OUT" <<'PY'
import csv, os, sys
out = sys.argv[1]
rows = list(csv.DictReader(open(os.path.join(out, "memory.csv"))))
def growth(col):
    at5 = next((int(r[col]) for r in rows if int(r["minute"]) >= 5 and int(r[col]) > 0), 0)
    end = max((int(r[col]) for r in rows[-3:] if int(r[col]) > 0), default=0)
    return at5, end, 100.0 * (end - at5) / at5 if at5 else float("nan")
for who, col in (("headless", "headless_rss_kb"), ("app", "app_rss_kb")):
    a, b, g = growth(col)
    print(f"{who}: resident {a/1024:.1f} MB at 5 min, {b/1024:.1f} MB at the end: {g:+.1f} %")
hours = (int(rows[-1]["minute"]) + 1) / 60.0
rrd = os.path.getsize(os.path.join(out, "headless.rrd")) if os.path.exists(os.path.join(out, "headless.rrd")) else 0
print(f"headless recording: {rrd/1e6:.2f} MB over {hours:.2f} h")
sess = int(rows[-1]["app_sessions_bytes"] or 0)
print(f"app session folder: {sess/1e6:.2f} MB over {hours:.2f} h")
PY

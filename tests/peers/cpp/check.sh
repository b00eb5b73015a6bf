#!/usr/bin/env bash
# check.sh - build igtl_peer and check it against pyigtl clients (about 6 s).
# Usage: cpp/check.sh   (PYTHON=... to pick the interpreter that has pyigtl;
#                        default ../.venv/bin/python if present, else python3)
set -uo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="${PYTHON:-}"
if [ -z "$PY" ]; then
  if [ -x "$HERE/../.venv/bin/python" ]; then PY="$HERE/../.venv/bin/python"; else PY=python3; fi
fi
BIN="$("$HERE/../build_cpp_peer.sh" "${BUILD_DIR:-$HERE/build}")" || { echo "build failed"; exit 1; }
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
pass=0; fail=0

run_case() {  # run_case NAME N MODE
  local name=$1 n=$2 mode=$3
  "$BIN" 0 "$n" 10 >"$TMP/$name.out" 2>"$TMP/$name.err" &
  local pid=$!
  local port=""
  for _ in $(seq 100); do
    port=$(sed -n 's/^LISTENING \([0-9]*\)$/\1/p' "$TMP/$name.err")
    [ -n "$port" ] && break
    sleep 0.05
  done
  echo "== $name (igtl_peer port $port, N=$n, client $mode)"
  "$PY" "$HERE/check_cpp_peer.py" client --port "$port" --n "$n" --mode "$mode" --expect "$TMP/$name.json" \
    | tee "$TMP/$name.client"
  wait "$pid"; local rc=$?
  "$PY" "$HERE/check_cpp_peer.py" verify --expect "$TMP/$name.json" --stdout "$TMP/$name.out" --rc "$rc" \
    | tee "$TMP/$name.verify"
  echo "-- igtl_peer stdout:"; sed 's/^/   /' "$TMP/$name.out"
  echo "-- igtl_peer stderr (tail):"; tail -n 6 "$TMP/$name.err" | sed 's/^/   /'
  pass=$((pass + $(cat "$TMP/$name.client" "$TMP/$name.verify" | grep -c '^PASS')))
  fail=$((fail + $(cat "$TMP/$name.client" "$TMP/$name.verify" | grep -c '^FAIL')))
}

run_case raw 20 raw
run_case v2 8 v2
run_case pyigtl 20 pyigtl
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]

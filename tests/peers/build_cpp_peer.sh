#!/usr/bin/env bash
# build_cpp_peer.sh [OUT_DIR] - build cpp/igtl_peer against Debian's OpenIGTLink 1.11.
# Installs the Debian packages it needs when missing (root; 'apt-get update' only
# when the install fails without it), configures once, rebuilds incrementally.
# Progress goes to stderr; the only stdout line is the absolute path of the binary.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
SRC="$HERE/cpp"
OUT="${1:-$SRC/build}"
PKGS=(libopenigtlink-dev cmake g++ make)

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  if [ "$(id -u)" != 0 ]; then
    echo "build_cpp_peer.sh: missing Debian packages ${missing[*]} and not root" >&2
    exit 1
  fi
  echo "build_cpp_peer.sh: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  if ! apt-get install -y --no-install-recommends "${missing[@]}" >&2; then
    apt-get update >&2
    apt-get install -y --no-install-recommends "${missing[@]}" >&2
  fi
fi

mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
if [ ! -f "$OUT/CMakeCache.txt" ]; then
  cmake -S "$SRC" -B "$OUT" -DCMAKE_BUILD_TYPE=Release >&2
fi
cmake --build "$OUT" >&2
echo "$OUT/igtl_peer"

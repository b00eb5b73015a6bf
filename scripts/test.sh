#!/usr/bin/env bash
# The one test command: installs what the tests need (Debian packages for software Vulkan,
# Xvfb and screenshots; the pinned Rerun CLI in a local virtualenv), then runs formatting,
# clippy and every test target.
set -euo pipefail
cd "$(dirname "$0")/.."

# `cargo run --release` must build on a fresh machine: no crate may need a system -dev package.
python3 scripts/check-no-system-libs.py

# A fresh build of everything below takes several GB under target/ (README, "Tests"): say so
# up front rather than fail mid-link with "No space left on device".
NEED_GB=8
free_gb=$(df -Pk . | awk 'NR==2 {print int($4 / 1048576)}')
if [ "$free_gb" -lt "$NEED_GB" ] && [ ! -d target/debug ]; then
  echo "scripts/test.sh: warning: ${free_gb} GB free here; a fresh build needs about ${NEED_GB} GB" >&2
fi

APT_PACKAGES=(
  mesa-vulkan-drivers libvulkan1          # lavapipe: wgpu's software adapter
  xvfb xauth x11-utils imagemagick        # a real window under Xvfb and screenshots of it
  libxkbcommon-x11-0 libx11-xcb1 libxcursor1 libxi6 libxrandr2 libwayland-client0 libegl1
  libx11-6                                # tests/support/wm_close.py: a close button's message
  fonts-dejavu-core
  libopenigtlink-dev cmake g++ make       # the OpenIGTLink C++ reference library, for the link's peer test
  chromium                                # a real browser renders the trainee's report (tests/core/teaching.rs)
)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  else
    echo "scripts/test.sh: missing Debian packages (run as root to install): ${missing[*]}" >&2
    exit 1
  fi
fi

RERUN_VERSION=0.36.3
PYIGTL_VERSION=0.3.4
if ! .venv/bin/rerun --version 2>/dev/null | grep -q "$RERUN_VERSION" \
  || ! .venv/bin/python -c "import pyigtl" 2>/dev/null; then
  python3 -m venv .venv
  .venv/bin/pip install --quiet --disable-pip-version-check \
    "rerun-sdk==$RERUN_VERSION" "pyigtl==$PYIGTL_VERSION"
fi
# The link's peer built on the OpenIGTLink C++ reference library (tests/link/peers.rs).
NEEDLESTEER_IGTL_PEER="$(tests/peers/build_cpp_peer.sh target/igtl-peer)"
export NEEDLESTEER_IGTL_PEER
export PATH="$PWD/.venv/bin:$PATH"
NEEDLESTEER_CHROMIUM="$(command -v chromium)"
export NEEDLESTEER_CHROMIUM
export RERUN_ANALYTICS=off
# The Vulkan loader and winit want a runtime dir; CI has none.
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
  XDG_RUNTIME_DIR="$(mktemp -d)"
  export XDG_RUNTIME_DIR
fi

cargo fmt --all -- --check
cargo clippy --all-targets -- -D warnings
cargo test --all-targets
# The core and its CLI must build without the GUI, GPU and Rerun stack.
cargo check --no-default-features --bins --lib

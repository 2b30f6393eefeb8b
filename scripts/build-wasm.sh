#!/usr/bin/env bash
# Builds the wasm package into pkg/ (release: the page's timings depend on it).
#   scripts/build-wasm.sh          the page users get
#   scripts/build-wasm.sh faults   the browser tests' build: adds a call that panics on purpose
set -euo pipefail
cd "$(dirname "$0")/.."
features=()
if [ "${1:-}" = "faults" ]; then
  features=(-- --features faults)
fi
wasm-pack build --release --target web --out-dir pkg --no-pack "${features[@]}"

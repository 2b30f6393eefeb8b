#!/usr/bin/env bash
# Builds the wasm package into pkg/ (release: the page's timings depend on it).
set -euo pipefail
cd "$(dirname "$0")/.."
wasm-pack build --release --target web --out-dir pkg --no-pack

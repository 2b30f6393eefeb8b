#!/usr/bin/env bash
# Builds the wasm package into pkg/ (the `wasm` profile: release with whole-program LTO; the
# page's timings depend on it), then shrinks it with binaryen's wasm-opt (the npm package, pinned
# in package.json: Debian's is too old for the reference types rustc now emits).
#   scripts/build-wasm.sh          the page users get
#   scripts/build-wasm.sh faults   the browser tests' build: adds a call that panics on purpose
#   scripts/build-wasm.sh bench    adds the timing page's functions (bench.html)
set -euo pipefail
cd "$(dirname "$0")/.."
features=()
if [ $# -gt 0 ]; then
  features=(-- --features "$*")
fi
# wasm-pack's own wasm-opt would be fetched from GitHub: the pinned one is run below.
wasm-pack build --profile wasm --no-opt --target web --out-dir pkg --no-pack "${features[@]}"
# wasm-opt takes a minute: its output is kept by its input's hash, so a start with nothing
# changed reuses it.
cache=target/wasm-opt
mkdir -p "$cache"
key=$(sha256sum pkg/skelanim_bg.wasm | cut -c1-32)
if [ ! -f "$cache/$key.wasm" ]; then
  # The features rustc's wasm32 target turns on by default.
  node_modules/.bin/wasm-opt -O2 --enable-bulk-memory --enable-nontrapping-float-to-int \
    --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue \
    pkg/skelanim_bg.wasm -o "$cache/$key.tmp"
  find "$cache" -name '*.wasm' -mtime +7 -delete
  mv "$cache/$key.tmp" "$cache/$key.wasm"
fi
cp "$cache/$key.wasm" pkg/skelanim_bg.wasm
echo "build-wasm: pkg/skelanim_bg.wasm $(wc -c < pkg/skelanim_bg.wasm) bytes, $(gzip -9 -c pkg/skelanim_bg.wasm | wc -c) gzipped"

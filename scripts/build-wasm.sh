#!/usr/bin/env bash
# Builds the two wasm packages (the `wasm` profile: release with whole-program LTO; the page's
# timings depend on it) and shrinks each with binaryen's wasm-opt (the npm package, pinned in
# package.json: Debian's is too old for the reference types rustc now emits):
#   pkg/          draws with WebGPU or WebGL2 (the `webgl` feature)
#   pkg-webgpu/   draws with WebGPU only, without wgpu's WebGL2 backend: the page loads it where
#                 the browser offers a WebGPU adapter (www/wasm.ts)
#   scripts/build-wasm.sh          the page users get
#   scripts/build-wasm.sh faults   the browser tests' build: adds a call that panics on purpose
#   scripts/build-wasm.sh bench    adds the timing page's functions (bench.html)
set -euo pipefail
cd "$(dirname "$0")/.."
# wasm-opt takes a minute: its output is kept by its input's hash, so a start with nothing
# changed reuses it.
cache=target/wasm-opt
mkdir -p "$cache"

# build OUT_DIR FEATURES...
build() {
  local out=$1
  shift
  # wasm-pack's own wasm-opt would be fetched from GitHub: the pinned one is run below.
  wasm-pack build --profile wasm --no-opt --target web --out-dir "$out" --no-pack -- --features "$*"
  local key
  key=$(sha256sum "$out/skelanim_bg.wasm" | cut -c1-32)
  if [ ! -f "$cache/$key.wasm" ]; then
    # The features rustc's wasm32 target turns on by default.
    node_modules/.bin/wasm-opt -O2 --enable-bulk-memory --enable-nontrapping-float-to-int \
      --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue \
      "$out/skelanim_bg.wasm" -o "$cache/$key.tmp"
    mv "$cache/$key.tmp" "$cache/$key.wasm"
  fi
  cp "$cache/$key.wasm" "$out/skelanim_bg.wasm"
  echo "build-wasm: $out/skelanim_bg.wasm $(wc -c < "$out/skelanim_bg.wasm") bytes, $(gzip -9 -c "$out/skelanim_bg.wasm" | wc -c) gzipped"
}

build pkg webgl "$@"
build pkg-webgpu "$@"
find "$cache" -name '*.wasm' -mtime +7 -delete

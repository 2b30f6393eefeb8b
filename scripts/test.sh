#!/usr/bin/env bash
# npm test: every check and test — formatting, lints (native and wasm32), Rust unit and CLI
# tests, shader validation, the TypeScript type check, and the browser tests in Chromium on
# both renderer paths (WebGPU and WebGL2).
set -euo pipefail
cd "$(dirname "$0")/.."
step() { echo; echo "== $*"; }

step "setup"
bash scripts/setup.sh --test

step "cargo fmt --check"
cargo fmt --check
step "cargo clippy (native)"
cargo clippy --all-targets -- -D warnings
step "cargo clippy (wasm32)"
cargo clippy --lib --target wasm32-unknown-unknown --all-features -- -D warnings
step "cargo clippy (wasm32, WebGPU only: pkg-webgpu/)"
cargo clippy --lib --target wasm32-unknown-unknown -- -D warnings

step "cargo test"
cargo test

step "build the page (release wasm, type check, vite build)"
bash scripts/build-wasm.sh faults
npx tsc -p tsconfig.json
npx vite build --logLevel warn

step "browser tests (Playwright + Chromium, WebGPU and WebGL2)"
npx playwright test

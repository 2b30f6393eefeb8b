#!/usr/bin/env bash
# npm run bench: native criterion benchmarks, then the same model build timed in wasm in Chromium.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --test
cargo bench --bench model
cargo bench --bench deform
bash scripts/build.sh bench
npx vite preview --host 127.0.0.1 --port 4173 --strictPort > /dev/null 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
for _ in $(seq 50); do curl -sf http://127.0.0.1:4173/ > /dev/null && break; sleep 0.2; done
echo "== wasm (release, headless Chromium)"
node scripts/wasm-bench.mjs
echo "== editor: dragging a joint and refining on release (headless Chromium, both renderers)"
node scripts/edit-bench.mjs

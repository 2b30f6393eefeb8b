#!/usr/bin/env bash
# A static build of the page into dist/ (what the browser tests serve); any arguments are the
# wasm's features (scripts/build-wasm.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build-wasm.sh "$@"
npx tsc -p tsconfig.json
npx vite build --logLevel warn

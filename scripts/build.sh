#!/usr/bin/env bash
# A static build of the page into dist/ (what the browser tests serve).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build-wasm.sh
npx tsc -p tsconfig.json
npx vite build --logLevel warn

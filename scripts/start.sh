#!/usr/bin/env bash
# npm start: set up, build the wasm in release mode and serve the page on loopback.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build-wasm.sh
echo
echo "skelanim is at http://127.0.0.1:5173/  (Ctrl+C stops it)"
echo
exec npx vite --host 127.0.0.1 --port 5173 --strictPort

#!/usr/bin/env bash
# Runs every fuzz target for a while (default 600 s each), one after another, each from its seeds
# and the corpus it has grown; prints executions and crashes per target.
#   bash fuzz/run.sh [SECONDS [TARGET...]]
set -uo pipefail
cd "$(dirname "$0")"
secs=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(picture gif files deform track bvh)
export RUSTC_BOOTSTRAP=1
cargo fuzz build -O -a -s none || exit 1
for t in "${targets[@]}"; do
  mkdir -p corpus/$t
  seeds=()
  [ -d seeds/$t ] && seeds=(seeds/$t)
  len=4096
  case $t in picture|gif) len=65536 ;; bvh) len=16384 ;; esac
  cargo fuzz run -O -a -s none "$t" "corpus/$t" "${seeds[@]}" -- \
    -max_total_time="$secs" -max_len="$len" -rss_limit_mb=4096 -timeout=20 -print_final_stats=1 \
    > "logs-$t.txt" 2>&1
  status=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "logs-$t.txt" | grep -o '[0-9]*$')
  crashes=$(ls artifacts/$t 2>/dev/null | wc -l)
  echo "$t: exit $status, ${execs:-?} executions, $crashes artifacts"
done

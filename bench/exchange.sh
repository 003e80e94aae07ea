#!/usr/bin/env bash
# Cost of one coupling exchange (lockstep step with almost no physics) and the validation
# scene's wall time, over udpm (separate processes, private network namespace) and memq
# (one process). Prints a table; run after a Release build:  bench/exchange.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The exchange: the validation scene for 0.2 s (10,000 steps), output off: per step the
# coordinator sends STEP, the DEM one window of one disk (~1 us), the FEM one solve (~10 us).
sed -e 's/duration = 1.0/duration = 0.2/' -e 's/^\[output\]/[output]\nenabled = false/' \
  "$here/scenes/validation_balanced.toml" > "$tmp/exchange.toml"
sed -e "s#out/validation_balanced.h5#$tmp/full.h5#" \
  "$here/scenes/validation_balanced.toml" > "$tmp/full.toml"
per_step() { sed -n 's/.*s wall, \([0-9.]*\) us per coupling step.*/\1/p'; }
wall() { sed -n 's/.*steps in \([0-9.]*\) s wall.*/\1/p'; }
run() {  # $1 = udpm|memq, $2 = scene
  if [ "$1" = memq ]; then "$build/launch/gleb_inprocess" --quiet --overwrite "$2" 2>&1
  else "$here/launch/run_scene.sh" --quiet --overwrite --build "$build" "$2" 2>&1; fi
}
printf '%-6s %-34s %12s %12s\n' bus what "us/step" "wall s"
for bus in memq udpm; do
  o=$(run $bus "$tmp/exchange.toml")
  printf '%-6s %-34s %12s %12s\n' $bus "exchange, 2 nodes + coordinator" "$(echo "$o" | per_step)" "$(echo "$o" | wall)"
  o=$(run $bus "$tmp/full.toml")
  printf '%-6s %-34s %12s %12s\n' $bus "validation_balanced (3 nodes, 1 s)" "$(echo "$o" | per_step)" "$(echo "$o" | wall)"
done

#!/usr/bin/env bash
# Cost of a coupling window on the 159-disk layer (issue 13): microseconds per window of
# scenes/layer_159.toml (shortened, HDF5 to a temporary file), over udpm with separate processes
# (private network namespace, launch/run_scene.sh) and in one process (gleb_inprocess), for a
# "before" build and an "after" build (the latter at several bus spins), against the DEM alone
# (dem_bench, 159 disks, 1 thread, the same DEM steps per window). Runs alternate before/after
# so that a slow spell of the shared machine hits both; each cell is the median of the rounds.
#
#   bench/coupling.sh [--before DIR] [--after DIR] [--spins "0 5 20 50"] [--rounds N]
#                     [--duration S]
#     --before DIR   build without spin options (default /work/main/build; "" to skip)
#     --after DIR    build with --spin-us (default: build)
#     --spins LIST   spins of the after build, microseconds (default "0 5 20 50 200"; "-" is the
#                    bus's default)
#     --rounds N     rounds (default 3)
#     --duration S   simulated seconds (default 0.02)
#     --buses LIST   "udpm inproc" (default) or one of them
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
before=/work/main/build; after="$here/build"; spins="- 0 5 20 50 200"; rounds=3; duration=0.02
buses="udpm inproc"
while [ $# -gt 0 ]; do
  case "$1" in
    --before) before="$2"; shift ;;
    --after) after="$2"; shift ;;
    --spins) spins="$2"; shift ;;
    --rounds) rounds="$2"; shift ;;
    --duration) duration="$2"; shift ;;
    --buses) buses="$2"; shift ;;
    -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
    *) echo "coupling.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
case "$after" in /*) ;; *) after="$PWD/$after" ;; esac
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed -e "s#^duration = .*#duration = $duration#" -e "s#out/layer_159.h5#$tmp/layer.h5#" \
  "$here/scenes/layer_159.toml" > "$tmp/layer.toml"
window=$(sed -n 's/^window = //p' "$tmp/layer.toml")
dt=$(sed -n 's/^dt = //p' "$tmp/layer.toml")
steps=$(awk -v w="$window" -v d="$dt" 'BEGIN { printf "%d", w / d + 0.5 }')

per_window() { sed -n 's/.*s wall, \([0-9.]*\) us per coupling step.*/\1/p' | tail -1; }
run() {  # $1 = build, $2 = udpm|inproc, $3 = spin or "" (none) -> us per window, or "fail"
  local o sp=()
  [ -n "$3" ] && [ "$3" != - ] && sp=(--spin-us "$3")
  if [ "$2" = inproc ]; then
    o=$("$1/launch/gleb_inprocess" --quiet --overwrite "${sp[@]}" "$tmp/layer.toml" 2>&1)
  else
    o=$("$here/launch/run_scene.sh" --quiet --overwrite --build "$1" "${sp[@]}" "$tmp/layer.toml" 2>&1)
  fi
  local v; v=$(echo "$o" | per_window)
  echo "${v:-fail}"
}
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{ a[NR] = $1 } END {
  if (NR == 0) { print "-"; exit } if (NR % 2) print a[(NR + 1) / 2];
  else printf "%.1f\n", (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }
range() { tr ' ' '\n' | grep -v '^$' | sort -g | awk 'NR == 1 { lo = $1 } { hi = $1 } END {
  if (NR) printf "%s-%s", lo, hi; else print "-" }'; }

# The cases: "label|build|spin" (spin "" = the before build, no option).
cases=()
[ -n "$before" ] && cases+=("before|$before|")
for s in $spins; do
  if [ "$s" = - ]; then cases+=("after, default spin|$after|-"); else cases+=("after, spin $s us|$after|$s"); fi
done
declare -A res
for r in $(seq 1 "$rounds"); do
  for c in "${cases[@]}"; do
    IFS='|' read -r label b s <<< "$c"
    for bus in $buses; do
      res["$label|$bus"]+=" $(run "$b" $bus "$s")"
    done
  done
  echo "round $r of $rounds done" >&2
done

# The DEM alone: best and median particle-steps per second -> us per window.
dem="$after/bench/dem_bench"; [ -x "$dem" ] || dem="$before/bench/dem_bench"
demline=$("$dem" --disks 159 --threads 1 --rolling 1 2>/dev/null | awk '$1 == 159 { print $(NF - 5), $(NF - 4) }')
read -r dbest dmed <<< "$demline"
dem_us=$(awk -v r="$dmed" -v n="$steps" 'BEGIN { if (r > 0) printf "%.1f", 159 * n / r; else print "" }')
dem_best=$(awk -v r="$dbest" -v n="$steps" 'BEGIN { if (r > 0) printf "%.1f", 159 * n / r; else print "" }')

ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.2f", a / b; else print "-" }'; }
echo
echo "layer_159, $duration s, window $window s = $steps DEM steps; $rounds rounds, median (range) us per window"
printf '%-24s %18s %18s %9s %9s %12s\n' case "udpm" "in-process" "udpm/DEM" "inpr/DEM" "udpm/inpr"
for c in "${cases[@]}"; do
  IFS='|' read -r label b s <<< "$c"
  u=$(echo "${res[$label|udpm]:-}" | median); i=$(echo "${res[$label|inproc]:-}" | median)
  ur=$(echo "${res[$label|udpm]:-}" | range); ir=$(echo "${res[$label|inproc]:-}" | range)
  printf '%-24s %18s %18s %9s %9s %12s\n' "$label" "$u ($ur)" "$i ($ir)" \
    "$(ratio "$u" "$dem_us")" "$(ratio "$i" "$dem_us")" "$(ratio "$u" "$i")"
done
printf '%-24s %18s   (best chunk %s us; dem_bench, 159 disks, 1 thread, %s steps)\n' \
  "DEM alone" "${dem_us:--}" "${dem_best:--}" "$steps"

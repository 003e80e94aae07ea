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
#     --targets      instead: issue 13's targets, this build (--after) only, side by side
#                    (layer_159 0.1 s and layer_2385 20 ms at 2 DEM threads over udpm and in one
#                    process against the DEM alone; validation_balanced 1 s over udpm and with
#                    coupling.scheme = "implicit" in one process, wall and deviation from the
#                    point-mass solution; the 5 s paper run projected), median of --rounds
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
before=/work/main/build; after="$here/build"; spins="- 0 5 20 50 200"; rounds=3; duration=0.02
buses="udpm inproc"; targets=0
while [ $# -gt 0 ]; do
  case "$1" in
    --before) before="$2"; shift ;;
    --after) after="$2"; shift ;;
    --spins) spins="$2"; shift ;;
    --rounds) rounds="$2"; shift ;;
    --duration) duration="$2"; shift ;;
    --buses) buses="$2"; shift ;;
    --targets) targets=1 ;;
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

ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (a + 0 > 0 && b + 0 > 0) printf "%.2f", a / b; else print "-" }'; }
if [ $targets -eq 1 ]; then
  b="$after"
  # A shipped scene shortened to $2 s (0: as shipped), its output in $tmp; extra lines under
  # [dem] from $3.
  scene() {
    local f="$tmp/$1.toml"
    sed -e "s#out/$1.h5#$tmp/$1.h5#" "$here/scenes/$1.toml" > "$f"
    [ "$2" != 0 ] && sed -i "s#^duration = .*#duration = $2#" "$f"
    [ -n "${3:-}" ] && sed -i "s#^\[dem\]\$#[dem]\n$3#" "$f"
    echo "$f"
  }
  wall_of() { sed -n 's/.*done: [0-9]* steps in \([0-9.]*\) s wall.*/\1/p' | tail -1; }
  dem_us() {  # $1 disks, $2 threads, $3 DEM steps per window -> median us per window
    "$b/bench/dem_bench" --disks "$1" --threads "$2" --rolling 1 2>/dev/null |
      awk -v n="$1" -v s="$3" '$1 == n { r = $(NF - 4); if (r > 0) printf "%.1f", n * s / r }'
  }
  l159=$(scene layer_159 0.1); l2385=$(scene layer_2385 0 "threads = 2"); vb=$(scene validation_balanced 0)
  declare -A m
  for r in $(seq 1 "$rounds"); do
    m[l159u]+=" $("$here/launch/run_scene.sh" --quiet --overwrite --build "$b" "$l159" 2>&1 | wall_of)"
    m[l159i]+=" $("$b/launch/gleb_inprocess" --quiet --overwrite "$l159" 2>&1 | wall_of)"
    m[l2385u]+=" $("$here/launch/run_scene.sh" --quiet --overwrite --build "$b" "$l2385" 2>&1 | wall_of)"
    m[l2385i]+=" $("$b/launch/gleb_inprocess" --quiet --overwrite "$l2385" 2>&1 | wall_of)"
    m[vbu]+=" $("$here/launch/run_scene.sh" --quiet --overwrite --build "$b" "$vb" 2>&1 | wall_of)"
    m[vbdev]=$("$b/bench/fem_bench" --compare "$tmp/validation_balanced.h5" | sed -n 's/.*solution \([0-9.e+-]*\) %.*/\1/p')
    t0=$(date +%s.%N)
    "$b/launch/gleb_implicit" --quiet --overwrite "$vb" --set coupling.scheme=implicit \
      --set "output.file=\"$tmp/vb_implicit.h5\"" > /dev/null 2>&1
    m[vbi]+=" $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.3f", b - a }')"
    m[vbidev]=$("$b/bench/fem_bench" --compare "$tmp/vb_implicit.h5" | sed -n 's/.*solution \([0-9.e+-]*\) %.*/\1/p')
    m[d159]+=" $(dem_us 159 1 5)"
    m[d2385]+=" $(dem_us 2385 2 5)"
    echo "round $r of $rounds done" >&2
  done
  med() { echo "${m[$1]}" | median; }
  # Wall per simulated second: the stepping's wall over the simulated time; the DEM alone: its
  # us per window over the window.
  ps() { awk -v w="$1" -v d="$2" 'BEGIN { if (w + 0 > 0) printf "%.1f", w / d; else print "-" }'; }
  dps() { awk -v u="$1" -v w="$2" 'BEGIN { if (u + 0 > 0) printf "%.1f", u * 1e-6 / w; else print "-" }'; }
  d159=$(dps "$(med d159)" 2e-6); d2385=$(dps "$(med d2385)" 2e-6)
  u159=$(ps "$(med l159u)" 0.1); i159=$(ps "$(med l159i)" 0.1)
  u2385=$(ps "$(med l2385u)" 0.02); i2385=$(ps "$(med l2385i)" 0.02)
  echo
  echo "issue 13's targets, build $b, $rounds rounds (median); wall s per simulated s unless said"
  printf '%-46s %12s %12s %8s  %s\n' case measured "DEM alone" ratio target
  printf '%-46s %12s %12s %8s  %s\n' "layer_159 0.1 s, udpm (window 2e-6 s)" "$u159" "$d159" "$(ratio "$u159" "$d159")" "<= 1.3"
  printf '%-46s %12s %12s %8s  %s\n' "layer_159 0.1 s, in one process" "$i159" "$d159" "$(ratio "$i159" "$d159")" "<= 1.15"
  printf '%-46s %12s %12s %8s  %s\n' "layer_159 udpm / in one process" "" "" "$(ratio "$u159" "$i159")" "<= 1.1"
  printf '%-46s %12s %12s %8s  %s\n' "layer_2385 20 ms, udpm, 2 DEM threads" "$u2385" "$d2385" "$(ratio "$u2385" "$d2385")" "<= 1.1"
  printf '%-46s %12s %12s %8s  %s\n' "layer_2385 20 ms, in one process, 2 threads" "$i2385" "$d2385" "$(ratio "$i2385" "$d2385")" "<= 1.1"
  printf '%-46s %12s %12s %8s  %s\n' "validation_balanced 1 s, udpm: wall s" "$(med vbu)" "" "" "<= 3 s"
  printf '%-46s %12s %12s %8s  %s\n' "  its deviation, % of p-p" "${m[vbdev]:--}" "" "" "<= 0.1 %"
  printf '%-46s %12s %12s %8s  %s\n' "validation_balanced 1 s, implicit: wall s" "$(med vbi)" "" "" "(one process)"
  printf '%-46s %12s %12s %8s  %s\n' "  its deviation, % of p-p" "${m[vbidev]:--}" "" "" ""
  printf '%-46s %12s %12s %8s  %s\n' "paper run, 5 s of layer_159, udpm: min" "$(awk -v a="$u159" 'BEGIN { printf "%.1f", a * 5 / 60 }')" "" "" "<= 3 min"
  printf '%-46s %12s %12s %8s  %s\n' "  in one process: min" "$(awk -v a="$i159" 'BEGIN { printf "%.1f", a * 5 / 60 }')" "" "" ""
  exit 0
fi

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

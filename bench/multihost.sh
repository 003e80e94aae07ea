#!/usr/bin/env bash
# Cost of a coupling window across hosts (issue 17): microseconds per window of a scene run on
# one host (launch/run_scene.sh: private network namespace, udpm ttl=0 on its loopback) and on
# three test hosts (tests/multihost/net.sh: network namespaces with one veth each on a
# bridge, udpm ttl=1; the coordinator and logger on host a, dem_node on b, fem_node on c;
# launch/run_scene.sh --hosts, ssh stood in for by tests/multihost/fake_ssh.sh). Runs
# alternate so that a slow spell of the shared machine hits both; each cell is the median of
# the rounds. Needs root (network namespaces). The hosts are removed at the end.
#
#   bench/multihost.sh [--scene SCENE] [--duration S] [--rounds N] [--build DIR]
#     --scene SCENE  default scenes/layer_159.toml (also: scenes/validation_balanced.toml)
#     --duration S   simulated seconds (default 0.02)
#     --rounds N     default 3
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
scene="$here/scenes/layer_159.toml"; duration=0.02; rounds=3; build="$here/build"
while [ $# -gt 0 ]; do
  case "$1" in
    --scene) scene="$2"; shift ;;
    --duration) duration="$2"; shift ;;
    --rounds) rounds="$2"; shift ;;
    --build) build="$2"; shift ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "multihost.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
case "$build" in /*) ;; *) build="$PWD/$build" ;; esac
[ "$(id -u)" -eq 0 ] || { echo "multihost.sh: needs root (network namespaces)" >&2; exit 2; }
tmp=$(mktemp -d)
p="glebbench$$"
trap 'bash "$here/tests/multihost/net.sh" down "$p" 3; rm -rf "$tmp"' EXIT
bash "$here/tests/multihost/net.sh" up "$p" 3 || exit 1
name=$(basename "$scene" .toml)
sed -e "s#^duration = .*#duration = $duration#" -e "s#out/$name.h5#out/run.h5#" "$scene" > "$tmp/s.toml"
cat > "$tmp/hosts.toml" <<EOF
[hosts.a]
ssh = "$p-h1"
interface = "eth0"
[hosts.b]
ssh = "$p-h2"
interface = "eth0"
[hosts.c]
ssh = "$p-h3"
interface = "eth0"
[nodes]
coordinator = "a"
logger_node = "a"
dem_node = "b"
fem_node = "c"
EOF
export GLEB_SSH="$here/tests/multihost/fake_ssh.sh"
one=(); three=()
per_window() { sed -n 's/.* \([0-9.]*\) us per coupling step.*/\1/p' | tail -n 1; }
cd "$tmp" || exit 1
for r in $(seq 1 "$rounds"); do
  a=$("$here/launch/run_scene.sh" --quiet --overwrite --build "$build" s.toml 2>&1 | per_window)
  b=$("$here/launch/run_scene.sh" --quiet --overwrite --build "$build" --hosts hosts.toml s.toml 2>&1 | per_window)
  echo "round $r: one host $a us per window, three hosts $b" >&2
  one+=("$a"); three+=("$b")
done
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }
m1=$(median "${one[@]}"); m3=$(median "${three[@]}")
echo
echo "$name, $duration s, $rounds rounds (median, us per coupling window):"
echo
echo "| setup | us per window | x one host |"
echo "|---|---|---|"
echo "| one host (loopback, udpm ttl=0) | $m1 | 1.00 |"
awk -v a="$m1" -v b="$m3" 'BEGIN {printf "| three hosts (veth + bridge, udpm ttl=1) | %s | %.2f |\n", b, b / a}'

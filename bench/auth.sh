#!/usr/bin/env bash
# The cost of authenticating the bus (docs/protocol.md, "Authentication"): the same build, the
# nodes of SCENE started by hand over udpm inside a private network namespace, with and without
# --key-file, rounds alternating; prints microseconds per coupling window (the coordinator's
# summary) side by side and the medians.
#   bench/auth.sh SCENE.toml [ROUNDS] [BUILD]      (root or unprivileged user namespaces)
# Give a short scene writing to a scratch file (it is run 2 x ROUNDS times).
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
S=$(realpath "$1"); rounds=${2:-3}; B=$(realpath "${3:-$here/build}")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
head -c 32 /dev/urandom > "$tmp/key"; chmod 600 "$tmp/key"
un=(unshare -n); [ "$(id -u)" -eq 0 ] || un=(unshare -rn)
one() {
  local k=""; [ "$1" = key ] && k="--key-file $tmp/key"
  timeout 600 "${un[@]}" bash -c "ip link set lo up && ip route add 224.0.0.0/4 dev lo
    url='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608'
    for n in fem_node dem_node logger_node; do $B/\$n/\$n --scene $S --url \"\$url\" $k & done
    $B/coordinator/coordinator --scene $S --url \"\$url\" $k 2>&1 |
      sed -n 's/.* \([0-9.]*\) us per coupling step.*/\1/p'
    wait" 2>/dev/null
}
a=(); b=()
printf "%-6s %14s %14s\n" round "no key (us)" "key (us)"
for r in $(seq 1 "$rounds"); do
  x=$(one nokey); y=$(one key); a+=("$x"); b+=("$y")
  printf "%-6s %14s %14s\n" "$r" "$x" "$y"
done
med() { printf "%s\n" "$@" | sort -g | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }
ma=$(med "${a[@]}"); mb=$(med "${b[@]}")
printf "%-6s %14s %14s   key / no key = %s\n" median "$ma" "$mb" \
  "$(awk -v a="$ma" -v b="$mb" 'BEGIN {printf "%.3f", b / a}')"

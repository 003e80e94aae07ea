#!/usr/bin/env bash
# Runs a scene as separate processes on LCM: the coordinator and the nodes the scene needs
# (`coordinator --check` lists them): fem_node unless it has no [beam] (a DEM-only scene),
# dem_node if it has [dem], logger_node unless output.enabled = false. By default inside a
# private network namespace (udpm with ttl=0 on its loopback only). Returns non-zero if any
# node fails, naming it. A scene of coupling.scheme = "implicit" runs in one process instead
# (build/launch/gleb_implicit, docs/coupling.md "Implicit windows"; no --resume, no --hosts).
#
#   launch/run_scene.sh [options] SCENE.toml
#     --inprocess       all nodes as threads on one memq:// bus (gleb_inprocess)
#     --no-netns        use the current network namespace (still udpm ttl=0)
#     --record FILE     also record the whole bus with lcm-logger (lossy by design: the HDF5
#                       written by logger_node is the complete record)
#     --build DIR       build directory with the binaries (default: build)
#     --url URL         LCM URL (default udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608)
#     --spin-us N       spin of every bus wait before it blocks, in microseconds (0: off;
#                       default: the bus's, common/bus.hpp); adds spin_us=N to the URL
#     --quiet           no progress lines
#     --overwrite       replace an existing output file (else the run is refused); the run
#                       writes to FILE's .partial.h5 and renames it only at a normal end
#     --resume          continue an interrupted run from its last complete checkpoint
#                       (output.checkpoint_interval; docs/checkpoint.md): the same scene file,
#                       the result bitwise the uninterrupted run's
#     --hosts FILE      run the nodes on several hosts (docs/multihost.md): FILE names each
#                       node's host, its ssh destination and interface (udpm ttl=1 there);
#                       every host is checked before the first step (reachable, the node
#                       built, the same protocol and scene, the multicast route), and every
#                       node on every host is stopped on error or Ctrl-C. $GLEB_SSH replaces
#                       "ssh -o BatchMode=yes -o ConnectTimeout=5".
#     --print-commands  with --hosts: print each host's commands (and where the run's key
#                       is) instead of starting them
set -uo pipefail
# Ctrl-C must stop a run even when our parent ignores SIGINT (a non-interactive shell does so
# for its background jobs, and bash cannot trap a signal ignored on entry): restore the
# default dispositions once, then the traps below hold.
if [ -z "${GLEB_SIGNALS_RESET:-}" ]; then
  exec env --default-signal=INT,TERM GLEB_SIGNALS_RESET=1 bash "$0" "$@"
fi
here=$(cd "$(dirname "$0")/.." && pwd)
build="$here/build"; inprocess=0; netns=1; record=""; quiet=0; spin=; overwrite=0; resume=0; hosts=""; print_cmds=0
url="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"
args=("$@")
while [ $# -gt 0 ]; do
  case "$1" in
    --inprocess) inprocess=1 ;;
    --no-netns) netns=0 ;;
    --record) record="$2"; shift ;;
    --build) build="$2"; shift ;;
    --url) url="$2"; shift ;;
    --spin-us) spin="$2"; shift ;;
    --quiet) quiet=1 ;;
    --overwrite) overwrite=1 ;;
    --resume) resume=1 ;;
    --hosts) hosts="$2"; shift ;;
    --print-commands) print_cmds=1 ;;
    -h|--help) sed -n '2,30p' "$0"; exit 0 ;;
    -*) echo "run_scene: unknown option $1" >&2; exit 2 ;;
    *) scene="$1" ;;
  esac
  shift
done
[ -n "${scene:-}" ] || { echo "run_scene: give a scene file" >&2; exit 2; }
if [ -n "$spin" ]; then
  case "$url" in *\?*) url="$url&spin_us=$spin" ;; *) url="$url?spin_us=$spin" ;; esac
fi
case "$build" in /*) ;; *) build="$PWD/$build" ;; esac
for b in coordinator fem_node dem_node logger_node gleb_inprocess gleb_summary gleb_hosts; do
  [ -x "$build/$b/$b" ] || [ -x "$build/launch/$b" ] || [ -x "$build/tools/$b" ] || {
    echo "run_scene: $b not built in $build (cmake --build $build)" >&2; exit 2; }
done
bin() { for d in "$build/$1" "$build/launch" "$build/tools"; do [ -x "$d/$1" ] && { echo "$d/$1"; return; }; done; }

# Validate the whole scene before any node starts (and find the checkpoint to resume at).
rs=(); [ $resume -eq 1 ] && rs=(--resume last)
checkerr=$(mktemp /tmp/gleb_check.XXXXXX)
check=$("$(bin coordinator)" --scene "$scene" --check "${rs[@]}" 2>"$checkerr"); crc=$?
if [ $crc -ne 0 ]; then
  # coupling.scheme = "implicit" runs in one process (launch/implicit.hpp), not on the bus.
  if grep -q 'runs in one process, not on the bus' "$checkerr" && [ $resume -eq 0 ] && [ -z "$hosts" ] &&
     [ -x "$(bin gleb_implicit)" ]; then
    rm -f "$checkerr"
    q=(); [ $quiet -eq 1 ] && q=(--quiet); [ $overwrite -eq 1 ] && q+=(--overwrite)
    exec "$(bin gleb_implicit)" "${q[@]}" "$scene"
  fi
  cat "$checkerr" >&2; rm -f "$checkerr"; exit 2
fi
cat "$checkerr" >&2; rm -f "$checkerr"  # its warnings, if any
if [ $resume -eq 1 ]; then
  at=$(echo "$check" | sed -n 's/^resume: \([0-9]*\).*/\1/p')
  rs=(--resume "$at")
  [ -z "${GLEB_IN_NETNS:-}" ] && echo "run_scene: resuming at step $at $(echo "$check" | sed -n 's/^resume: [0-9]* //p')" >&2
fi
nodes=$(echo "$check" | sed -n 's/^nodes: //p')
output=$(echo "$check" | sed -n 's/^output: //p')
if [ -n "$output" ] && [ -e "$output" ]; then
  if [ $overwrite -eq 0 ]; then
    echo "run_scene: $output exists (a previous result): pass --overwrite to replace it, or set output.file" >&2
    exit 2
  fi
  [ -z "${GLEB_IN_NETNS:-}" ] && echo "run_scene: --overwrite: $output will be replaced if this run ends normally" >&2
fi

summary() {
  if [ -n "$output" ] && [ -f "$output" ]; then "$(bin gleb_summary)" "$output"; fi
}

if [ $inprocess -eq 1 ]; then
  q=(); [ $quiet -eq 1 ] && q=(--quiet)
  [ -n "$spin" ] && q+=(--spin-us "$spin")
  q+=(--overwrite "${rs[@]}")  # checked above
  "$(bin gleb_inprocess)" "${q[@]}" "$scene"; rc=$?
  [ $rc -eq 0 ] && summary
  exit $rc
fi

if [ -n "$hosts" ]; then
  [ "$url" = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608" ] && [ -z "$spin" ] || {
    echo "run_scene: --hosts gives every node its URL (the hosts file's [bus]): drop --url/--spin-us" >&2; exit 2; }
  [ $inprocess -eq 0 ] && [ -z "$record" ] || {
    echo "run_scene: --hosts runs processes on their hosts: not with --inprocess or --record" >&2; exit 2; }
  [ -f "$hosts" ] || { echo "run_scene: --hosts $hosts: no such file" >&2; exit 2; }
  plan=$("$(bin gleb_hosts)" "$hosts" --nodes "$nodes" --gleb "$here" --build "$build") || exit 2
  netns=0
elif [ $print_cmds -eq 1 ]; then
  echo "run_scene: --print-commands needs --hosts FILE" >&2; exit 2
fi

# Re-run inside a private network namespace: loopback up, multicast routed to it.
if [ $netns -eq 1 ] && [ -z "${GLEB_IN_NETNS:-}" ]; then
  if [ "$(id -u)" -eq 0 ]; then un=(unshare -n); else un=(unshare -rn); fi
  exec "${un[@]}" env GLEB_IN_NETNS=1 bash -c \
    'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$0" "$@"' "$0" "${args[@]}"
fi

declare -A pid
# Every process of the run, the coordinator included. Stopping: SIGTERM to all (each node and
# the coordinator stop within ~0.1 s, the logger closing its file marked incomplete), then
# SIGKILL to whatever is left after 1 s. Across hosts the local ends (ssh) get 6 s: each
# host's remote_node.sh SIGKILLs its process 5 s after the SIGTERM and then ends, cleaning up
# after itself (killed earlier, it would leave its 5 s timer behind on a loaded host).
stop_all() {
  local tries=20
  [ -n "$hosts" ] && { hosts_stop; tries=120; }  # the lifeline ends: every host stops its processes
  for n in "${!pid[@]}"; do kill -TERM "${pid[$n]}" 2>/dev/null; kill -CONT "${pid[$n]}" 2>/dev/null; done
  for _ in $(seq 1 $tries); do
    alive=0
    for n in "${!pid[@]}"; do kill -0 "${pid[$n]}" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    sleep 0.05
  done
  for n in "${!pid[@]}"; do kill -KILL "${pid[$n]}" 2>/dev/null; done
  wait 2>/dev/null
}
trap 'echo "run_scene: interrupted, stopping the nodes" >&2; stop_all; exit 130' INT TERM

# A run id of this launch only: two runs of one scene on one bus never share channels.
rid=$(od -An -N6 -tx1 /dev/urandom | tr -d ' \n')
# ... and a key of this launch only (32 random bytes in a file only we can read, removed at
# the end): every message carries an HMAC-SHA256 tag under it, so nobody else on the bus can
# write into the run (docs/protocol.md, "Authentication").
# With GLEB_RUN_KEY_FILE set, its key instead (a tool of yours on the run's bus that must be
# heard; tests/faults: an insider sending malformed messages under the key).
if [ -n "${GLEB_RUN_KEY_FILE:-}" ]; then
  [ "$(stat -c %s "$GLEB_RUN_KEY_FILE" 2>/dev/null || echo 0)" -ge 16 ] || {
    echo "run_scene: GLEB_RUN_KEY_FILE=$GLEB_RUN_KEY_FILE: not a key file of at least 16 bytes" >&2; exit 2; }
  key=$GLEB_RUN_KEY_FILE
else
  keydir=$(mktemp -d /tmp/gleb_key.XXXXXX) && chmod 700 "$keydir"
  head -c 32 /dev/urandom > "$keydir/key" && chmod 600 "$keydir/key"
  trap 'rm -rf "$keydir"' EXIT
  key=$keydir/key
fi
id=(--run-id "$rid" --key-file "$key" "${rs[@]}")

if [ -n "$record" ]; then
  lcm-logger --lcm-url="$url" -f "$record" -q >/dev/null 2>&1 &
  pid[lcm-logger]=$!
fi
declare -A label
for n in $nodes coordinator; do label[$n]=$n; done
if [ -z "$hosts" ]; then
  for n in $nodes; do
    "$(bin "$n")" --scene "$scene" --url "$url" "${id[@]}" &
    pid[$n]=$!
  done
  if [ $quiet -eq 1 ]; then
    "$(bin coordinator)" --scene "$scene" --url "$url" "${id[@]}" 2> >(grep -v '^\[coordinator\] t = ' >&2) &
  else
    "$(bin coordinator)" --scene "$scene" --url "$url" "${id[@]}" &
  fi
  cpid=$!
else
  . "$here/launch/hosts.sh"   # start_on_hosts: preflight, the key, the lifeline, every process
  start_on_hosts || exit $?
  cpid=${pid[coordinator]}
fi
pid[coordinator]=$cpid

# Watch every node while the coordinator runs: one that dies (killed, crashed, exit != 0) is
# named at once (within 0.1 s), and the run is stopped; the coordinator would only notice
# after its retries. A node that ends normally (after STOP) just leaves the watch.
fail=""
watch=" $nodes "
while kill -0 "$cpid" 2>/dev/null && [ -z "$fail" ]; do
  for n in $watch; do
    p=${pid[$n]}
    kill -0 "$p" 2>/dev/null && continue
    wait "$p"; r=$?
    unset "pid[$n]"; watch=${watch/ $n / }
    # exit 4: stopped by the coordinator's STOP (ok = 0) after a failure elsewhere, which the
    # coordinator names (docs/protocol.md).
    # exit 3: the node's heartbeat ran out, no word from the coordinator: it is the one at fault.
    if [ -n "$hosts" ] && [ $r -eq 255 ]; then fail="$fail ${label[$n]}(its ssh connection failed)";
    elif [ $r -ge 128 ]; then fail="$fail ${label[$n]}(killed by signal $((r - 128)))";
    elif [ $r -eq 3 ]; then fail="$fail ${label[coordinator]}(silent: ${label[$n]} heard nothing from it for its heartbeat timeout)";
    elif [ $r -ne 0 ] && [ $r -ne 4 ]; then fail="$fail ${label[$n]}(exit $r)"; fi
  done
  [ -z "$fail" ] && sleep 0.1
done
if [ -n "$fail" ]; then
  echo "run_scene: FAILED:$fail while the coordinator ran; stopping the run" >&2
  # A node that reported its own ERROR (exit 1): let the coordinator print it and stop the
  # others (0.5 s at most); a killed or crashed node: stop everything now.
  case "$fail" in *"(exit "*) for _ in 1 2 3 4 5; do kill -0 "$cpid" 2>/dev/null || break; sleep 0.1; done ;; esac
  stop_all
  exit 1
fi
wait $cpid; crc=$?
unset "pid[coordinator]"

# Every node ends when the coordinator stops it, or by its heartbeat timeout when the
# coordinator has gone: bounded waits, then nothing is left running. After a failed
# coordinator the nodes are stopped at once.
# (SIGCONT too: a stopped node, SIGSTOP, would hold its SIGTERM until then.)
[ $crc -ne 0 ] && for n in $watch; do kill -TERM "${pid[$n]}" 2>/dev/null; kill -CONT "${pid[$n]}" 2>/dev/null; done
for n in $watch; do
  p=${pid[$n]}
  for _ in $(seq 1 150); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$p" 2>/dev/null; then
    kill -KILL "$p" 2>/dev/null; wait "$p" 2>/dev/null
    fail="$fail ${label[$n]}(did not stop)"
    continue
  fi
  wait "$p"; r=$?
  if [ $crc -ne 0 ] && { [ $r -eq 143 ] || [ $r -eq 1 ] || [ $r -eq 4 ]; }; then :;  # stopped with the run
  elif [ $r -ge 128 ]; then fail="$fail ${label[$n]}(killed by signal $((r - 128)))";
  elif [ $r -ne 0 ]; then fail="$fail ${label[$n]}(exit $r)"; fi
  unset "pid[$n]"
done
if [ -n "$record" ]; then kill -INT "${pid[lcm-logger]}" 2>/dev/null; wait "${pid[lcm-logger]}" 2>/dev/null; fi
if [ $crc -ne 0 ] || [ -n "$fail" ]; then
  echo "run_scene: FAILED: coordinator exit $crc${fail:+; nodes:$fail}" >&2
  exit 1
fi
summary

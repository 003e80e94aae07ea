#!/usr/bin/env bash
# Runs one gleb process on its host for a multi-host launcher (launch/run_scene.sh --hosts,
# docs/multihost.md), started there by ssh:
#
#   bash launch/remote_node.sh BINARY ARGS...
#
# Our stdin is the launcher's lifeline (ssh carries it): when it reaches end of file the
# launcher has gone (stopped, killed, its ssh connection lost), and the process is stopped
# with SIGTERM. SIGTERM, SIGINT and SIGHUP to us are passed on the same way. Exits with the
# process's exit code (128+N: killed by signal N), which ssh hands back to the launcher.
set -u
exec 3<&0                          # a background job's stdin would be /dev/null
"$@" < /dev/null &
proc=$!
# SIGTERM, and SIGKILL if the process has not ended 5 s later. The 5 s are a plain `sleep`
# (its output going nowhere, so that it holds no pipe of the launcher's open), waited for
# beside the process: no subshell, which a SIGTERM in the instant it forks could leave behind.
sleeper="" killed=""
stop() {
  kill -TERM "$proc" 2>/dev/null; kill -CONT "$proc" 2>/dev/null
  if [ -z "$sleeper" ] && [ -z "$killed" ]; then
    sleep 5 < /dev/null > /dev/null 2>&1 &
    sleeper=$!
  fi
}
trap stop TERM INT HUP
{ while read -r -u 3 _; do :; done; kill -TERM $$ 2>/dev/null; } &
lifeline=$!
exec 3<&-
rc=0
for ((i = 0; i < 100000; i++)); do  # bounded: each pass ends with the process, a signal or the 5 s
  ended=""
  if [ -n "$sleeper" ]; then wait -n -p ended "$proc" "$sleeper"; else wait -n -p ended "$proc"; fi
  st=$?
  if [ "${ended:-}" = "$proc" ]; then rc=$st; proc=""; break; fi
  if [ -n "$sleeper" ] && [ "${ended:-}" = "$sleeper" ]; then  # 5 s after the SIGTERM
    kill -KILL "$proc" 2>/dev/null
    sleeper="" killed=1
  fi
  kill -0 "$proc" 2>/dev/null || break  # (a trap cut the wait short)
done
if [ -n "$proc" ]; then wait "$proc" 2>/dev/null && rc=0 || { r=$?; [ $r -ne 127 ] && rc=$r; }; fi
kill "$lifeline" 2>/dev/null
[ -n "$sleeper" ] && kill "$sleeper" 2>/dev/null
exit "$rc"

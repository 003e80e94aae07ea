# Sourced by launch/run_scene.sh for --hosts FILE (docs/multihost.md): starts every process of
# the run on the host the hosts file names, after checking every host. Uses run_scene.sh's
# variables (plan, scene, nodes, rid, key, rs, quiet, print_cmds, pid, label) and bin().
#
# plan (build/launch/gleb_hosts): one line per process, the coordinator last:
#   NODE HOST SSH GLEB BUILD URL        (SSH "-": this host, no ssh)

# The remote login shell must be bash (the commands are quoted with printf %q).
# shellcheck disable=SC2206
set -f; ssh_cmd=(${GLEB_SSH:-ssh -o BatchMode=yes -o ConnectTimeout=5 -o ServerAliveInterval=5 -o ServerAliveCountMax=3}); set +f
# Every check, copy and clean-up on a host ends within this (a hung mount, a stuck ssh).
HOST_TIMEOUT=${GLEB_HOST_TIMEOUT:-30}

# runner DEST: the command that runs a shell command on the host (DEST "-": here).
runner() { if [ "$1" = "-" ]; then echo bash -c; else printf '%s\n' "${ssh_cmd[@]}" "$1"; fi; }
# on DEST CMD: CMD on the host, stdin passed on, bounded by HOST_TIMEOUT.
on() {
  local r; mapfile -t r < <(runner "$1")
  timeout "$HOST_TIMEOUT" "${r[@]}" "$2"
}
qq() { printf '%q' "$1"; }

# The key's path on a host: ours here; a copy elsewhere (never the same path: with a shared
# /tmp a copy onto itself would empty it).
host_key() { if [ "$1" = "-" ]; then echo "$key"; else echo "/tmp/gleb_key.$rid.remote/key"; fi; }

# The command that runs process N of the plan on its host (wrapped: when the launcher's
# lifeline on stdin ends, the process is stopped).
node_cmd() {  # N HOST DEST GLEB BUILD URL [wrap]
  local exe="$5/$1/$1" w=""
  [ "${7:-}" = wrap ] && w="exec bash $(qq "$4/launch/remote_node.sh") "
  printf 'cd %s && %s%s --scene %s --url %s --host %s --run-id %s --key-file %s' \
    "$(qq "$PWD")" "$w" "$(qq "$exe")" "$(qq "$scene")" "$(qq "$6")" "$(qq "$2")" "$rid" \
    "$(qq "$(host_key "$3")")"
  for a in "${rs[@]}"; do printf ' %s' "$(qq "$a")"; done
}

hosts_cleanup() {
  local d
  for d in $(echo "$plan" | awk '$3 != "-" {print $3}' | sort -u); do
    on "$d" "rm -rf /tmp/gleb_key.$rid.remote" < /dev/null > /dev/null 2>&1 &
  done
  wait 2>/dev/null  # each bounded by HOST_TIMEOUT
  rm -rf "${lifedir:-/nonexistent}" ${keydir:+"$keydir"}
}

# Stopping across hosts (run_scene.sh's stop_all calls it first): the lifeline ends, so every
# remote_node.sh stops its process (SIGTERM, then SIGKILL after 5 s); the local ends (ssh, or
# this host's remote_node.sh) get SIGTERM too, and stop_all waits for them, bounded.
hosts_stop() {
  if [ -n "${lifeline_fd:-}" ]; then exec {lifeline_fd}>&-; lifeline_fd=""; fi
}

# Every host before the first step: reachable, the node built there, its build's protocol
# and the scene it reads the same as here, its bus URL allowed (the multicast route out of the
# named interface). All differences are named, then the run is refused (exit 2).
hosts_preflight() {
  local here_check want_hash want_proto bad="" n h dest g b u out rc got unreachable=" "
  here_check=$("$(bin coordinator)" --scene "$scene" --check "${rs[@]}") || return 2
  want_hash=$(sed -n 's/^hash: //p' <<< "$here_check")
  want_proto=$(sed -n 's/^protocol: //p' <<< "$here_check")
  # Paths go onto the hosts' command lines: plain characters only (no quoting surprises).
  local p
  for p in "$PWD" "$scene" ${output:+"$output"}; do
    case "$p" in *[!A-Za-z0-9_./+-]*)
      echo "run_scene: --hosts: the path '$p' holds a character other than letters, digits and _./+- (the hosts' command lines carry it): use a plain path" >&2
      return 2 ;;
    esac
  done
  while read -r n h dest g b u; do
    label[$n]="$n on $h"
    local exe="$b/$n/$n" where="host $h (ssh $dest)" extra=""
    [ "$dest" = "-" ] && where="host $h (this host)"
    case "$unreachable" in *" $dest "*) continue ;; esac
    # The logger's host: an earlier result there is not replaced without --overwrite.
    [ "$n" = logger_node ] && [ -n "$output" ] && [ "$overwrite" -eq 0 ] && extra="
[ -e $output ] && { echo 'gleb-preflight: $output exists there (a previous result): pass --overwrite to replace it'; exit 94; }"
    out=$(on "$dest" "cd $PWD 2>/dev/null || { echo 'gleb-preflight: no directory $PWD there'; exit 90; }
[ -x $exe ] || { echo 'gleb-preflight: $n is not built there ($exe)'; exit 91; }
[ -f $scene ] || { echo 'gleb-preflight: no scene file $scene in $PWD there'; exit 92; }
[ -f $g/launch/remote_node.sh ] || { echo 'gleb-preflight: no $g/launch/remote_node.sh there'; exit 93; }$extra
$exe --scene $scene --url $(qq "$u") --host $h --check ${rs[*]} 2>&1" \
      < /dev/null 2>&1); rc=$?
    if [ $rc -eq 124 ]; then
      bad="$bad
  $where: no answer within $HOST_TIMEOUT s (GLEB_HOST_TIMEOUT)"
    elif [ $rc -eq 255 ] && [ "$dest" != "-" ]; then
      unreachable="$unreachable$dest "
      bad="$bad
  $where cannot be reached: $(echo "$out" | tail -n 1)"
    elif [ $rc -ge 90 ] && [ $rc -le 94 ]; then
      bad="$bad
  $where: $(echo "$out" | sed -n 's/^gleb-preflight: //p' | tail -n 1)"
    elif [ $rc -ne 0 ]; then
      bad="$bad
  $where: $n --check failed (exit $rc): $( (echo "$out" | grep -E 'error|refused' || echo "$out") | grep -v '^$' | tail -n 1)"
    else
      got=$(sed -n 's/^protocol: //p' <<< "$out")
      [ "$got" = "$want_proto" ] || bad="$bad
  $where: $n's build speaks protocol ${got:-(none)}, this launcher's $want_proto (build one source on every host)"
      got=$(sed -n 's/^hash: //p' <<< "$out")
      [ "$got" = "$want_hash" ] || bad="$bad
  $where: the scene $scene there differs from this one (hash $got, here $want_hash)"
    fi
  done <<< "$plan"
  if [ -n "$bad" ]; then
    echo "run_scene: --hosts $hosts: refused before the first step:$bad" >&2
    return 2
  fi
  [ "$quiet" -eq 1 ] || echo "run_scene: every host checked: $(echo "$plan" | awk '{printf "%s%s on %s", (NR>1?", ":""), $1, $2}')" >&2
}

start_on_hosts() {
  local n h dest g b u d cmd
  if [ "$print_cmds" -eq 1 ]; then
    trap - EXIT  # the key stays: the commands below need it
    echo "# The run's key is $key: copy it to /tmp/gleb_key.$rid.remote/key on every other host"
    echo "# (scp, mode 600), then run each host's commands (the coordinator last)."
    while read -r n h dest g b u; do
      if [ "$dest" = "-" ]; then echo "# on host $h (this host):"; else echo "# on host $h (ssh $dest):"; fi
      echo "$(node_cmd "$n" "$h" "$dest" "$g" "$b" "$u")"
    done <<< "$plan"
    exit 0
  fi
  trap hosts_cleanup EXIT
  hosts_preflight || return 2
  for d in $(echo "$plan" | awk '$3 != "-" {print $3}' | sort -u); do
    # Our own directory (mode 700), or one that is already ours (hosts sharing /tmp).
    local kd="/tmp/gleb_key.$rid.remote"
    on "$d" "umask 077 && { mkdir -m 700 $kd 2>/dev/null || { [ -d $kd ] && [ ! -L $kd ] && [ -O $kd ]; }; } && cat > $kd/key" \
      < "$key" || { echo "run_scene: cannot copy the run's key to $d" >&2; return 1; }
  done
  # The lifeline: every process's stdin, whose only writer is this launcher. When the
  # launcher ends (even by SIGKILL), every remote_node.sh sees its end and stops its process.
  lifedir=$(mktemp -d /tmp/gleb_life.XXXXXX)
  mkfifo "$lifedir/lifeline"
  # Opened read-write first (never blocks), then every process reads a read-only copy: the
  # launcher's own write end is then the only one, and nobody waits on the FIFO's open.
  exec {lifeline_fd}<> "$lifedir/lifeline"
  exec {life_r}< "$lifedir/lifeline"
  rm -f "$lifedir/lifeline"
  local r
  while read -r n h dest g b u; do
    cmd=$(node_cmd "$n" "$h" "$dest" "$g" "$b" "$u" wrap)
    mapfile -t r < <(runner "$dest")
    # A simple command (no function, no subshell): $! is ssh, or this host's bash running
    # remote_node.sh, so that stop_all's signals reach it.
    if [ "$n" = coordinator ] && [ "$quiet" -eq 1 ]; then
      "${r[@]}" "$cmd" <&"$life_r" {lifeline_fd}>&- {life_r}<&- 2> >(grep -v '^\[coordinator\] t = ' >&2) &
    else
      "${r[@]}" "$cmd" <&"$life_r" {lifeline_fd}>&- {life_r}<&- &
    fi
    pid[$n]=$!
  done <<< "$plan"
  exec {life_r}<&-
}

#!/usr/bin/env bash
# A stand-in for ssh in tests/multihost (GLEB_SSH): `fake_ssh.sh DEST CMD...` runs CMD by a
# shell in network namespace DEST (a test host, tests/multihost/net.sh), as `ssh DEST CMD...`
# runs it by the login shell on host DEST: the words joined by spaces, stdin, stdout, stderr
# and the exit code passed through; 255 (ssh's code) when there is no such host.
dest=$1; shift
[ -e "/run/netns/$dest" ] || { echo "ssh: connect to host $dest port 22: No route to host" >&2; exit 255; }
exec ip netns exec "$dest" bash -c "$*"

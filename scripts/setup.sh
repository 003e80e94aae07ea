#!/usr/bin/env bash
# Installs gleb's Debian packages (idempotent). Needs root or sudo.
set -euo pipefail
PKGS=(build-essential cmake pkg-config liblcm-dev liblcm-bin libeigen3-dev libfftw3-dev
      libhdf5-dev libglib2.0-dev libtomlplusplus-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev libvtk9-dev libssl-dev
      slurmctld slurmd slurm-client munge
      iproute2 util-linux procps python3-numpy python3-h5py python3-matplotlib python3-scipy)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PKGS[@]} packages present"
  exit 0
fi
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -qq
# Slurm and munge (the Slurm study test starts its own daemons in a scratch directory) must not
# start services on install: deny it for this install where nothing else does.
if [ ! -e /usr/sbin/policy-rc.d ]; then
  printf '#!/bin/sh\n# gleb setup.sh: no service starts during its install\nexit 101\n' |
    $SUDO tee /usr/sbin/policy-rc.d > /dev/null && $SUDO chmod 755 /usr/sbin/policy-rc.d
  trap '$SUDO rm -f /usr/sbin/policy-rc.d' EXIT
fi
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

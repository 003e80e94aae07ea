#!/usr/bin/env bash
# The main job on a fresh machine: install the Debian packages, build, and run the default
# scene (the paper's section-4 validation, balanced case) as separate processes on LCM.
#   scripts/run.sh [SCENE.toml] [launch options, see launch/run_scene.sh --help]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
scene=scenes/validation_balanced.toml
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then scene="$1"; shift; fi
# The main job may be run again: it replaces its own previous result (and says so).
exec launch/run_scene.sh --overwrite "$@" "$scene"

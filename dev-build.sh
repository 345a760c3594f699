#!/usr/bin/env bash
# Developer loop: build the plugin into build/dev (no pip) and print the
# variables that point tbbm at it:  eval "$(bash dev-build.sh)"
set -euo pipefail
cd "$(dirname "$0")"
cmake -S . -B build/dev -G Ninja -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE="$(command -v python)" >/dev/null
cmake --build build/dev >&2
echo "export TBBM_PLUGIN_DIR=$PWD/build/dev PYTHONPATH=$PWD/pylib"

#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds Tessera and runs the main job.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
build/bin/tessera plan configs/DB-3-ds.eqc --window 1280x1024

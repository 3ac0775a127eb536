#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds Tessera and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/fetch-data.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
# Only the GLFW window tests need a display; Xvfb gives them one.
xvfb-run -a ctest --test-dir build --output-on-failure -j "$(nproc)"

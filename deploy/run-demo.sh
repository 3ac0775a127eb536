#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds Tessera and runs the main job:
# the Stanford dragon rendered sort-last on three channels (direct send),
# the whole plan executed in one process, one thread per pipe.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/fetch-data.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
mkdir -p build/demo
build/bin/tessera plan configs/DB-3-ds.eqc --window 1280x1024 > build/demo/DB-3-ds.plan.txt
build/bin/tessera-worker render configs/DB-3-ds.eqc --scene configs/scenes/dragon.json \
  --window 1280x1024 --out build/demo/dragon-DB-3-ds.png --stats build/demo/dragon-DB-3-ds.json
echo "plan:  $PWD/build/demo/DB-3-ds.plan.txt"
echo "frame: $PWD/build/demo/dragon-DB-3-ds.png"
echo "stats: $PWD/build/demo/dragon-DB-3-ds.json"

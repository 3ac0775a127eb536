#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds Tessera and runs the main job: a
# tessera-server with three local render agents, and a demo session on it,
# the Stanford dragon rendered sort-last on three channels (direct send)
# across the agents. Writes the session's first frame, prints where it is and
# how to ask for more, and serves until interrupted.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/fetch-data.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
mkdir -p build/demo
build/bin/tessera plan configs/DB-3-ds.eqc --window 1280x1024 > build/demo/DB-3-ds.plan.txt

build/bin/tessera-server --workers tcp://127.0.0.1:0 --local-workers 3 \
  > build/demo/server.out 2> build/demo/server.log &
server=$!
trap 'kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true' EXIT
endpoint=""
for _ in $(seq 100); do
  endpoint=$(sed -n 's/^workers: //p' build/demo/server.out)
  [ -n "$endpoint" ] && break
  sleep 0.1
done
[ -n "$endpoint" ] || { cat build/demo/server.log; exit 1; }
# The agents register within seconds (each probes its GL context first).
for _ in $(seq 120); do
  [ "$(build/bin/tessera status --server "$endpoint" | grep -c alive || true)" -ge 3 ] && break
  sleep 0.5
done
session=$(build/bin/tessera submit configs/DB-3-ds.eqc --scene configs/scenes/dragon.json \
  --server "$endpoint" --window 1280x1024)
build/bin/tessera frame "$session" --server "$endpoint" --timeout-ms 120000 \
  -o build/demo/dragon-DB-3-ds.png
build/bin/tessera sessions --server "$endpoint"
echo "plan:    $PWD/build/demo/DB-3-ds.plan.txt"
echo "frame:   $PWD/build/demo/dragon-DB-3-ds.png"
echo "server:  $endpoint (log: $PWD/build/demo/server.log)"
echo "session: $session; more frames: build/bin/tessera frame $session --server $endpoint -o F.png"
echo "serving until interrupted (Ctrl-C)"
wait "$server"

#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds Tessera and runs the main job: a
# tessera-server with three local render agents, and a demo session on it,
# the Stanford dragon rendered sort-last on three channels (direct send)
# across the agents. Writes the session's first frame, prints the URL of the
# web page that shows it live, and serves until interrupted.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/fetch-data.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
mkdir -p build/demo
build/bin/tessera plan configs/DB-3-ds.eqc --window 1280x1024 > build/demo/DB-3-ds.plan.txt

# The page and the HTTP API on TESSERA_LISTEN (default 127.0.0.1:8080); the
# admin token is made here, so the demo's application key can be printed.
listen=${TESSERA_LISTEN:-127.0.0.1:8080}
admin_token=$(head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n')
TESSERA_ADMIN_TOKEN=$admin_token build/bin/tessera-server --workers tcp://127.0.0.1:0 \
  --listen "$listen" --local-workers 3 > build/demo/server.out 2> build/demo/server.log &
server=$!
trap 'kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true' EXIT
endpoint=""
url=""
grpc=""
for _ in $(seq 100); do
  endpoint=$(sed -n 's/^workers: //p' build/demo/server.out)
  url=$(sed -n 's/^http: //p' build/demo/server.out)
  grpc=$(sed -n 's/^grpc: //p' build/demo/server.out)
  [ -n "$endpoint" ] && [ -n "$url" ] && [ -n "$grpc" ] && break
  sleep 0.1
done
[ -n "$endpoint" ] && [ -n "$url" ] && [ -n "$grpc" ] || { cat build/demo/server.log; exit 1; }
# The agents register within seconds (each probes its GL context first).
export TESSERA_URL=$url
for _ in $(seq 120); do
  [ "$(TESSERA_API_KEY=$admin_token build/bin/tessera status | grep -c alive || true)" -ge 3 ] \
    && break
  sleep 0.5
done
key=$(curl -sf -X POST -H "Authorization: Bearer $admin_token" -d '{"name":"demo"}' \
  "$url/v1/applications" | python3 -c 'import json, sys; print(json.load(sys.stdin)["api_key"])')
export TESSERA_API_KEY=$key
session=$(build/bin/tessera submit configs/DB-3-ds.eqc --scene configs/scenes/dragon.json \
  --window 1280x1024 --interactive 0.5,0.1)
build/bin/tessera frame "$session" --timeout-ms 120000 -o build/demo/dragon-DB-3-ds.png
build/bin/tessera sessions
echo "plan:    $PWD/build/demo/DB-3-ds.plan.txt"
echo "frame:   $PWD/build/demo/dragon-DB-3-ds.png"
echo "server:  $url, agents at $endpoint (log: $PWD/build/demo/server.log)"
echo "key:     $key (the demo application's; TESSERA_API_KEY for the tessera command)"
echo "session: $session; a frame: TESSERA_URL=$url TESSERA_API_KEY=$key build/bin/tessera frame $session -o F.png"
echo "grpc:    $grpc, the same API over gRPC (clients/python: Client(\"$grpc\", api_key=...))"
echo "page:    $url/#key=$key&session=$session"
echo "serving until interrupted (Ctrl-C)"
wait "$server"

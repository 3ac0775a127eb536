# A Tessera cluster on one Docker host: tessera-server and render workers
# that join it. From the checkout, with Debian's docker-compose 1.29 or
# `docker compose` v2:
#
#   bash deploy/fetch-data.sh            # the data sets, into $TESSERA_DATA_DIR
#   export TESSERA_ADMIN_TOKEN=$(openssl rand -hex 16) TESSERA_JOIN_TOKEN=$(openssl rand -hex 32)
#   docker-compose -f deploy/docker-compose.yml up --build -d --scale worker=4
#
# The HTTP API and the page are on http://localhost:8080 (TESSERA_HTTP_PORT
# to change it), the API over gRPC on localhost:9090 (TESSERA_GRPC_PORT).
# Workers reach the server by its service name, each other by container
# address; only the API's ports are published. The data sets come
# from one host folder, TESSERA_DATA_DIR (default /var/cache/tessera/data),
# mounted read-only into the server (which checks a session's scene files)
# and every worker (which reads them). TESSERA_BINARIES=build/bin builds the
# images from a host build's executables instead of compiling (Dockerfile).
# tests/cluster/ runs the same topology in network namespaces and checks this
# file against it (tests/cluster/topology.py).
services:
  server:
    image: tessera-server:0.1.0
    build:
      context: ..
      dockerfile: deploy/Dockerfile
      target: server
      args:
        TESSERA_BINARIES: ${TESSERA_BINARIES:-}
    # Render clients send final images to the address the server advertises:
    # its service name, which every container on this network resolves.
    command:
      - --workers
      - tcp://0.0.0.0:7000
      - --advertise
      - server
      - --listen
      - 0.0.0.0:8080
      - --grpc-listen
      - 0.0.0.0:9090
      - --data
      - /var/lib/tessera
    environment:
      TESSERA_ADMIN_TOKEN: ${TESSERA_ADMIN_TOKEN:?set TESSERA_ADMIN_TOKEN to the admin token}
      TESSERA_JOIN_TOKEN: ${TESSERA_JOIN_TOKEN:?set TESSERA_JOIN_TOKEN to the agents' join token}
    ports:
      - "${TESSERA_HTTP_PORT:-8080}:8080"
      - "${TESSERA_GRPC_PORT:-9090}:9090"
    volumes:
      - tessera-data:/var/lib/tessera
      - ${TESSERA_DATA_DIR:-/var/cache/tessera/data}:/var/cache/tessera/data:ro
    healthcheck:
      test: ["CMD", "curl", "--fail", "--silent", "--show-error", "http://127.0.0.1:8080/healthz"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 10s
    restart: unless-stopped

  worker:
    image: tessera-worker:0.1.0
    build:
      context: ..
      dockerfile: deploy/Dockerfile
      target: worker
      args:
        TESSERA_BINARIES: ${TESSERA_BINARIES:-}
    # Replicas run one command, so each takes its name and the address its
    # peers reach it at from its own container ($$ is a literal $ here).
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        exec tessera-worker join tcp://server:7000
        --name "$$(hostname)" --advertise "$$(hostname -i)"
        --pipes 1 --backend osmesa
    # The join token is all a worker holds: its keys derive from it.
    environment:
      TESSERA_JOIN_TOKEN: ${TESSERA_JOIN_TOKEN:?set TESSERA_JOIN_TOKEN to the agents' join token}
    volumes:
      - ${TESSERA_DATA_DIR:-/var/cache/tessera/data}:/var/cache/tessera/data:ro
    depends_on:
      server:
        condition: service_healthy
    # Healthy while its agent runs (PID 1); whether the server lists it
    # alive is the server's to say (GET /v1/nodes), with a key no worker holds.
    healthcheck:
      test: ["CMD-SHELL", "kill -0 1"]
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 30s
    restart: unless-stopped

volumes:
  tessera-data:

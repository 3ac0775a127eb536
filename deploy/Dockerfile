# Tessera's images, from the checkout's root:
#
#   docker build -f deploy/Dockerfile --target server -t tessera-server:0.1.0 .
#   docker build -f deploy/Dockerfile --target worker -t tessera-worker:0.1.0 .
#
# (`docker-compose -f deploy/docker-compose.yml build` builds both.) The build
# stage compiles on Debian 12 with `deploy/install-deps.sh --build`: Debian's
# archive and nothing else, so it builds behind a proxy or without other
# registries. `--build-arg TESSERA_BINARIES=build/bin` takes the executables
# of a build on the host instead (a Debian 12 host, so the libraries match),
# which skips the compile: minutes instead of most of an hour on 2 cores.
#
# The runtime stages install only the shared libraries the executables load
# (tests/cluster/compose_cluster_test.py checks them with ldd) and run as the
# unprivileged user tessera. Data sets are not in any image: the compose file
# mounts the host's data folder (deploy/fetch-data.sh fills it) read-only at
# /var/cache/tessera/data. No registry serves debian:12 to an offline host:
# `deploy/make-base-image.sh` makes it with debootstrap.

FROM debian:12 AS build
ARG TESSERA_BINARIES=
WORKDIR /src
COPY deploy/install-deps.sh deploy/
RUN if [ -z "$TESSERA_BINARIES" ]; then \
      bash deploy/install-deps.sh --build && apt-get clean && rm -rf /var/lib/apt/lists/*; \
    fi
# The sources alone, so that a change to the docs, tests or configs compiles
# nothing again.
COPY CMakeLists.txt ./
COPY cmake cmake
COPY api api
COPY service service
COPY workers workers
RUN if [ -z "$TESSERA_BINARIES" ]; then \
      cmake -S . -B /tmp/build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTESSERA_TESTS=OFF \
      && cmake --build /tmp/build --target tessera tessera-server tessera-worker \
      && install -D -t /opt/tessera/bin /tmp/build/bin/tessera /tmp/build/bin/tessera-server \
           /tmp/build/bin/tessera-worker \
      && rm -rf /tmp/build; \
    fi
# A host build's executables, where TESSERA_BINARIES names their folder in
# the context (.dockerignore lets build/bin's three in).
COPY . /context
RUN set -e; \
    if [ -n "$TESSERA_BINARIES" ]; then \
      for b in tessera tessera-server tessera-worker; do \
        if [ ! -x "/context/$TESSERA_BINARIES/$b" ]; then \
          echo "TESSERA_BINARIES=$TESSERA_BINARIES: no executable $b in the build context" >&2; \
          exit 1; \
        fi; \
        install -D -t /opt/tessera/bin "/context/$TESSERA_BINARIES/$b"; \
      done; \
    fi; \
    rm -rf /context

# What both images share: the libraries tessera-server and the tessera CLI
# both load (the CLI speaks the server's API with its code), the user, the
# sample configs and scenes.
FROM debian:12 AS runtime
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libfmt9 liblz4-1 libprotobuf32 libspdlog1.10 libturbojpeg0 libspng0 libzmq5 libzstd1 \
      libsqlite3-0 libsodium23 \
 && apt-get clean && rm -rf /var/lib/apt/lists/* \
 && useradd --uid 10001 --user-group --no-create-home --home-dir /var/lib/tessera \
      --shell /usr/sbin/nologin tessera
COPY configs /usr/share/tessera/configs

# The HTTP and gRPC API and the page, curl for the health check. No GL and no
# OpenImageIO: the server draws nothing.
FROM runtime AS server
RUN apt-get update \
 && apt-get install -y --no-install-recommends curl ca-certificates libgrpc++1.51 \
 && apt-get clean && rm -rf /var/lib/apt/lists/* \
 && install -d -o tessera -g tessera -m 0700 /var/lib/tessera
COPY web /usr/share/tessera/web
COPY --from=build /opt/tessera/bin/tessera-server /usr/local/bin/
USER tessera
VOLUME /var/lib/tessera
EXPOSE 7000 8080 9090
ENTRYPOINT ["tessera-server", "--configs", "/usr/share/tessera/configs", \
            "--web", "/usr/share/tessera/web"]

# Mesa's llvmpipe behind EGL (surfaceless) and OSMesa renders on any host;
# on a GPU node the NVIDIA container runtime adds the driver's EGL vendor.
# The tessera CLI comes here, where its viewer's GL is anyway: `docker-compose
# exec worker tessera ...` asks the server from inside the network.
FROM runtime AS worker
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libopenimageio2.4 libvtk9.1 libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libglfw3 \
      libglew2.2 \
 && apt-get clean && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/tessera/bin/tessera-worker /opt/tessera/bin/tessera /usr/local/bin/
USER tessera
ENTRYPOINT ["tessera-worker"]

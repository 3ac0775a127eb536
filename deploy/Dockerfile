# Tessera's images, from the checkout's root:
#
#   docker build -f deploy/Dockerfile --target server -t tessera-server:0.1.0 .
#   docker build -f deploy/Dockerfile --target worker -t tessera-worker:0.1.0 .
#
# (`docker compose -f deploy/docker-compose.yml build` builds both.) One build
# stage on Debian 12 with the packages deploy/install-deps.sh lists, so the
# images are built as CI builds; two slim runtime stages with only the
# libraries the executables load, running as the unprivileged user tessera.

FROM debian:12 AS build
WORKDIR /src
COPY deploy/install-deps.sh deploy/fetch-data.sh deploy/
RUN bash deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
# The scenes' data sets, fetched before the sources come in so that a source
# change does not fetch them again.
RUN bash deploy/fetch-data.sh /var/cache/tessera/data
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
 && cmake --build build --target tessera-server tessera-worker tessera

# What the server and the workers share: the tessera CLI (so `docker exec`
# and health checks can ask the server), the sample configs and the user.
FROM debian:12-slim AS runtime
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libfmt9 liblz4-1 libopenimageio2.4 libprotobuf32 libspdlog1.10 libturbojpeg0 \
      libzmq5 libzstd1 libglfw3 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --uid 10001 --user-group --no-create-home --home-dir /var/lib/tessera \
      --shell /usr/sbin/nologin tessera
COPY --from=build /src/configs /usr/share/tessera/configs
COPY --from=build /src/build/bin/tessera /usr/local/bin/

# The state store (SQLite), the API keys' hashes (libsodium), curl for the
# health check.
FROM runtime AS server
RUN apt-get update \
 && apt-get install -y --no-install-recommends libsqlite3-0 libsodium23 curl \
 && rm -rf /var/lib/apt/lists/* \
 && install -d -o tessera -g tessera -m 0750 /var/lib/tessera
COPY --from=build /src/build/bin/tessera-server /usr/local/bin/
USER tessera
VOLUME /var/lib/tessera
EXPOSE 7000 8080
ENTRYPOINT ["tessera-server", "--configs", "/usr/share/tessera/configs"]

# Mesa's llvmpipe behind EGL (surfaceless) and OSMesa renders on any host;
# on a GPU node the NVIDIA container runtime adds the driver's EGL vendor.
FROM runtime AS worker
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libvtk9.1 libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libglfw3 \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /var/cache/tessera/data /var/cache/tessera/data
COPY --from=build /src/build/bin/tessera-worker /usr/local/bin/
USER tessera
ENTRYPOINT ["tessera-worker"]

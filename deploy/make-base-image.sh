#!/usr/bin/env bash
# Makes the base image deploy/Dockerfile builds on, debian:12 (tagged
# debian:12-slim too), from Debian's archive with debootstrap, for a Docker
# host that no image registry serves. A host that pulls from Docker Hub does
# not need it. Cleaned as the official image is: no apt cache, no lists.
#
#   bash deploy/make-base-image.sh [ROOTFS_DIR]
#
# Uses the engine that `docker` reaches (DOCKER_HOST). ROOTFS_DIR (default
# /var/cache/tessera/docker/bookworm) keeps the tree between runs, so the
# archive is read once; an image already tagged debian:12 is left as it is.
set -euo pipefail

rootfs="${1:-/var/cache/tessera/docker/bookworm}"
mirror="${TESSERA_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
docker="$(command -v /usr/bin/docker || command -v docker)"

if "$docker" image inspect debian:12 >/dev/null 2>&1; then
  exit 0
fi
if [[ ! -x "$rootfs/usr/bin/apt-get" ]]; then
  echo "make-base-image: debootstrap bookworm into $rootfs"
  rm -rf "$rootfs" "$rootfs.partial"
  mkdir -p "$(dirname "$rootfs")"
  debootstrap --variant=minbase bookworm "$rootfs.partial" "$mirror" >/dev/null
  # The point releases' and security updates' suites, as the official image has.
  cat > "$rootfs.partial/etc/apt/sources.list" <<EOF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb ${mirror%/debian}/debian-security bookworm-security main
EOF
  chroot "$rootfs.partial" apt-get clean
  rm -rf "$rootfs.partial"/var/lib/apt/lists/* "$rootfs.partial"/var/cache/apt/*.bin
  mv "$rootfs.partial" "$rootfs"
fi
echo "make-base-image: importing $rootfs as debian:12"
tar -C "$rootfs" --numeric-owner -c . | "$docker" import - debian:12 >/dev/null
"$docker" tag debian:12 debian:12-slim

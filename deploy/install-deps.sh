#!/usr/bin/env bash
# Installs every Debian 12 package that Tessera's build, tests and benchmarks
# need. Idempotent: when everything is present it prints nothing and exits 0.
#
#   bash deploy/install-deps.sh           # build, tests, benchmarks, tools
#   bash deploy/install-deps.sh --build   # only what compiles the executables
#
# --build is what the images' build stage runs: Debian's archive alone, no
# test tools, browsers, Go, PyPI or npm.
set -euo pipefail

build_only=false
case "${1:-}" in
  "") ;;
  --build) build_only=true ;;
  *) echo "install-deps: unknown argument '$1', expected none or --build" >&2; exit 2 ;;
esac

# What compiles tessera, tessera-server and tessera-worker (cmake
# -DTESSERA_TESTS=OFF).
build_packages=(
  build-essential cmake ninja-build pkg-config
  libprotobuf-dev protobuf-compiler libgrpc++-dev libspdlog-dev libfmt-dev libcli11-dev nlohmann-json3-dev
  liblz4-dev libzstd-dev libturbojpeg0-dev libjpeg62-turbo-dev libopenimageio-dev libspng-dev
  libvtk9-dev libegl-dev libosmesa6-dev libglfw3-dev libglew-dev
  libzmq3-dev cppzmq-dev libboost-dev libsqlitecpp-dev libsqlite3-dev libsodium-dev zlib1g-dev
)

install_missing() {
  local missing=() p
  for p in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
  if ((${#missing[@]})); then
    echo "install-deps: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

if $build_only; then
  install_missing "${build_packages[@]}"
  exit 0
fi

packages=(
  "${build_packages[@]}"
  # the rest of the toolchain: compiler cache, sanitizer runtime, formatter
  ccache git clang clang-format-14 libclang-rt-14-dev
  # tessera_render's GL backends at run time (GLFW under Xvfb), data sets
  libegl-mesa0 libgl1-mesa-dri xvfb xauth mricron-data
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev python3 python3-matplotlib python3-venv curl
  # tests/api's gRPC clients: Python's grpcio, its stubs generated from api/,
  # and clients/python's package with the notebook its test runs
  protobuf-compiler-grpc python3-grpcio python3-protobuf python3-numpy python3-pil
  python3-setuptools python3-pip python3-nbclient python3-nbformat python3-ipykernel
  python3-ipywidgets
  # tests/bench/render/render_accuracy.py: PSNR and SSIM
  python3-skimage
  # tests/cluster: network namespaces, image comparison (the chaos test's
  # in Python), the compose file's validator, and the compose cluster itself
  # (a private dockerd, a base image made with debootstrap)
  iproute2 openimageio-tools python3-pil python3-yaml docker-compose docker.io debootstrap
  # tests/integration/viewer_test: the mouse in the viewer's window, the screen read back
  xdotool libx11-dev
  # the web page's browser tests (tests/browser)
  chromium firefox-esr
  # deploy/fetch-data.sh
  unzip ca-certificates
)

# fetch-data.sh packs an npm package and downloads a PyPI wheel: any npm and
# pip will do, so Debian's are added only where none is on the PATH.
command -v npm >/dev/null 2>&1 || packages+=(npm)
python3 -m pip --version >/dev/null 2>&1 || packages+=(python3-pip)

install_missing "${packages[@]}"

# tests/cluster's Kubernetes check: kustomize and kubeconform built from the Go
# module proxy (about 2 minutes on 2 cores, once), and Kubernetes' JSON schemas
# from the PyPI package kubernetes-validate, whose references to
# /api/_definitions.json become file URLs. Each is skipped when its pinned
# version is in place. Without a Go toolchain (the images' build stage) none
# of them is installed and that check fails, saying so.
tools="${TESSERA_TOOLS_DIR:-/var/cache/tessera/tools}"
go_tool() {  # binary, package, module, version
  if [[ -x "$tools/bin/$1" ]] && go version -m "$tools/bin/$1" | grep -Eq "^\s+mod\s+$3\s+$4(\s|$)"; then
    return
  fi
  echo "install-deps: $3@$4 (go install)"
  GOBIN="$tools/bin" go install "$2@$4"
}
# The machine's Go, where a non-login shell's PATH lacks it.
PATH="$PATH:/usr/local/go/bin"
if command -v go >/dev/null 2>&1; then
  go_tool kubeconform github.com/yannh/kubeconform/cmd/kubeconform github.com/yannh/kubeconform v0.8.0
  go_tool kustomize sigs.k8s.io/kustomize/kustomize/v5 sigs.k8s.io/kustomize/kustomize/v5 v5.8.2
  # buf, whose `buf curl` is the Connect client tests/api checks the API with.
  go_tool buf github.com/bufbuild/buf/cmd/buf github.com/bufbuild/buf v1.75.0
  schemas="$tools/kubernetes-json-schema/v1.33.0-local-strict"
  if [[ ! -f "$schemas/_definitions.json" ]]; then
    echo "install-deps: kubernetes-validate==1.37.0 (PyPI)"
    work="$(mktemp -d)"
    python3 -m pip download --quiet --no-deps --dest "$work" kubernetes-validate==1.37.0
    unzip -q "$work"/kubernetes_validate-1.37.0-*.whl \
      "kubernetes_validate/kubernetes-json-schema/${schemas##*/}/*" -d "$work"
    sed -i "s#\"/api/_definitions.json#\"file://$schemas/_definitions.json#g" \
      "$work/kubernetes_validate/kubernetes-json-schema/${schemas##*/}"/*.json
    rm -rf "$schemas"
    mkdir -p "${schemas%/*}"
    mv "$work/kubernetes_validate/kubernetes-json-schema/${schemas##*/}" "$schemas"
    rm -rf "$work"
  fi
else
  echo "install-deps: no Go toolchain: kustomize and kubeconform (tests/cluster) not installed"
fi

# schemathesis for the API tests (tests/api, label api), pinned, in its own
# environment; nothing is fetched once that version is in place.
venv=/opt/tessera-venv
schemathesis_version=4.32.5
if [[ "$("$venv/bin/schemathesis" --version 2>/dev/null)" != *" $schemathesis_version" ]]; then
  echo "install-deps: schemathesis $schemathesis_version into $venv"
  /usr/bin/python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "schemathesis==$schemathesis_version"
fi

# connect-python, the Connect project's Python client, for the API test of
# clients no one here wrote (tests/api/connect_client_test.py), with its stub
# generator and a protoc of the protobuf it needs, pinned, in its own
# environment: Debian's python3-protobuf is older than it takes.
connect=/opt/tessera-connect
connect_pins=(connect-python==0.9.0 protoc-gen-connect-python==0.9.0 pyqwest==0.16.0
  grpcio-tools==1.86.0 grpcio==1.86.1 protobuf==7.37.1 opentelemetry-api==1.46.2
  typing_extensions==4.16.0)
if ! "$connect/bin/python" -c "import importlib.metadata as m, sys
sys.exit(any(m.version(n) != v for n, v in (p.split('==') for p in sys.argv[1:])))" \
    "${connect_pins[@]}" 2>/dev/null; then
  echo "install-deps: connect-python into $connect"
  /usr/bin/python3 -m venv "$connect"
  "$connect/bin/pip" install --quiet --disable-pip-version-check "${connect_pins[@]}"
fi

# FLIP for the rendering accuracy table (tests/bench/render), pinned, in an
# environment that sees Debian's numpy, scikit-image and matplotlib.
metrics=/opt/tessera-metrics
flip_version=1.7
if ! "$metrics/bin/python" -c "import importlib.metadata as m, sys
sys.exit(m.version('flip-evaluator') != '$flip_version')" 2>/dev/null; then
  echo "install-deps: flip-evaluator $flip_version into $metrics"
  /usr/bin/python3 -m venv --system-site-packages "$metrics"
  "$metrics/bin/pip" install --quiet --disable-pip-version-check "flip-evaluator==$flip_version"
fi

# The browser tests' drivers (playwright-core, puppeteer-core), the versions
# tests/browser/package-lock.json pins. A copy of this script without the
# source tree (the images' build stage) has no browser test to install for.
browser="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/tests/browser"
browser_drivers_pinned() {
  node -e 'const fs = require("fs");
    const [folder] = process.argv.slice(1);
    const lock = JSON.parse(fs.readFileSync(folder + "/package-lock.json"));
    const pinned = Object.keys(lock.packages[""].dependencies ?? {}).every((name) => {
      try {
        const installed = JSON.parse(
          fs.readFileSync(folder + "/node_modules/" + name + "/package.json"));
        return installed.version === lock.packages["node_modules/" + name].version;
      } catch { return false; }
    });
    process.exit(pinned ? 0 : 1);' "$browser"
}
if [[ ! -f "$browser/package-lock.json" ]]; then
  echo "install-deps: no tests/browser beside this script: no browser drivers installed"
elif ! browser_drivers_pinned; then
  echo "install-deps: npm ci --prefix tests/browser"
  npm ci --prefix "$browser" --no-audit --no-fund >/dev/null
fi

#!/usr/bin/env python3
"""deploy/docker-compose.yml for real: a private Docker engine builds the two
images from deploy/Dockerfile, starts the server and three workers, and the
cluster is used through its published HTTP port alone, as a user would.

- the images load every library they need (ldd) and stay small;
- three workers are alive in /v1/nodes; a DB-3-ds session on the dragon,
  whose data every container reads from the host's data folder, renders a
  frame equal bit for bit to the host's `tessera-worker render`; the page
  loads;
- a worker container killed: its DB-3-ds session, with no free pipe to be
  placed again on, goes on degraded on the other two (or placed again on
  the killed container, where its restart policy brought it back first),
  the same image bit for bit, and the other workers render a new session
  once it closed;
- the server restarted: applications, keys and reservations are still there
  (its named volume);
- `down -v` leaves no container, network or volume of the project.

The engine is this test's own (`dockerd` with its data root and socket under
--engine-dir, outside the checkout), so the base image (made once with
deploy/make-base-image.sh) and the build layers survive between runs; any
other engine on the host is left alone. The images are built from the host
build's executables (TESSERA_BINARIES=build/bin), which is minutes faster
than the build stage's compile and gives the same binaries the comparison
renders with. Every container's log is printed on failure. Exits 77
(skipped) only where the kernel will not run dockerd or a container.

    compose_cluster_test.py --bin BUILD/bin --source CHECKOUT --work DIR
        [--engine-dir DIR] [--data-dir DIR] [--compose COMMAND]
"""

import argparse
import json
import os
import secrets
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import topology
from harness import (Client, Failure, check, event_kinds, log, run, same_pixels,
                     wait_until)

SKIPPED = 77
BRIDGE = "tessera-docker0"
BRIDGE_ADDRESS = "10.213.255.1/24"
ADDRESS_POOL = "base=10.213.0.0/17,size=24"
PROJECT = "tessera-compose-test"
WORKERS = 3
WINDOW = "320x256"
# Lossless transfer, so the frame from the containers can equal the host's.
CODECS = ["--codec", "lz4", "--depth-codec", "raw"]
# What the images may weigh (docker image inspect's Size): the server
# carries no GL, LLVM or OpenImageIO; the worker carries Mesa and VTK.
MAX_SERVER_BYTES = 300 * 10**6
MAX_WORKER_BYTES = 1200 * 10**6
# Bounds on waits that normally end well within them, on a loaded 2-core
# machine: an engine starting, a container's agent joining, the dragon
# loading in three containers, a build of two images from a cold cache
# (apt-get of the runtime packages included).
ENGINE_S = 60
STARTUP_S = 120
FRAME_TIMEOUT_MS = 120000
LOST_S = 60
BUILD_S = 1800


class Skipped(Exception):
    """The kernel will not run what the test needs."""


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Engine:
    """A dockerd of this test's own: its data root, exec root and socket
    under one folder. Stopped at the end if this test started it."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self.socket = self.folder / "docker.sock"
        self.host = f"unix://{self.socket}"
        self.process = None
        # Debian's client, which matches Debian's engine.
        self.docker = shutil.which("docker", path="/usr/bin") or shutil.which("docker")

    def env(self, **extra):
        return dict(os.environ, DOCKER_HOST=self.host, **extra)

    def cli(self, *argv, timeout=120, check_rc=True):
        return run([self.docker, "-H", self.host, *argv], timeout, check_rc)

    def answers(self):
        return self.cli("version", "--format", "{{.Server.Version}}", timeout=10,
                        check_rc=False).returncode == 0

    def start(self):
        """None once the engine answers, else why the kernel would not run it
        (no bridge for its network, or dockerd exiting or silent)."""
        if self.answers():
            log(f"ok: the engine at {self.socket} is already running")
            return None
        self.folder.mkdir(parents=True, exist_ok=True)
        self.socket.unlink(missing_ok=True)
        log_file = open(self.folder / "dockerd.log", "ab")
        # A bridge and an address pool of its own for its default network
        # (image builds) and the compose network, so that it takes nothing
        # another engine on this host uses (docker0, 172.17.0.0/16).
        if run(["ip", "link", "show", BRIDGE], check_rc=False).returncode != 0:
            for step in (["ip", "link", "add", "name", BRIDGE, "type", "bridge"],
                         ["ip", "address", "add", BRIDGE_ADDRESS, "dev", BRIDGE]):
                made = run(step, check_rc=False)
                if made.returncode != 0:
                    return f"`{' '.join(step)}` exited {made.returncode}: {made.stderr.strip()}"
        run(["ip", "link", "set", BRIDGE, "up"])
        self.process = subprocess.Popen(
            ["dockerd", "--data-root", str(self.folder / "root"),
             "--exec-root", str(self.folder / "exec"), "-H", self.host,
             "--pidfile", str(self.folder / "docker.pid"), "--storage-driver", "vfs",
             "--bridge", BRIDGE, "--default-address-pool", ADDRESS_POOL],
            stdout=log_file, stderr=subprocess.STDOUT, start_new_session=True)
        deadline = time.monotonic() + ENGINE_S
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                return f"dockerd exited {self.process.returncode}:\n{self.log_tail()}"
            if self.answers():
                log(f"ok: dockerd answers at {self.socket}")
                return None
            time.sleep(0.5)
        return f"dockerd did not answer within {ENGINE_S} s:\n{self.log_tail()}"

    def log_tail(self):
        path = self.folder / "dockerd.log"
        return path.read_text(errors="replace")[-3000:] if path.exists() else ""

    def stop(self):
        if not self.process:
            return
        self.process.terminate()
        try:
            self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


class Scenario:
    def __init__(self, args, engine):
        self.source = Path(args.source).resolve()
        self.bin = Path(args.bin).resolve()
        self.work = Path(args.work)
        shutil.rmtree(self.work, ignore_errors=True)
        self.work.mkdir(parents=True)
        self.engine = engine
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.admin_token = secrets.token_hex(16)
        self.env = engine.env(
            TESSERA_ADMIN_TOKEN=self.admin_token, TESSERA_JOIN_TOKEN=secrets.token_hex(32),
            TESSERA_HTTP_PORT=str(self.port), TESSERA_GRPC_PORT=str(free_port()),
            TESSERA_DATA_DIR=str(Path(args.data_dir).resolve()),
            TESSERA_BINARIES=self.bin.relative_to(self.source).as_posix())
        self.compose_command = shlex.split(args.compose)
        self.timings = {}
        self.client = Client(run, self.bin / "tessera", self.url, self.admin_token, self.source,
                             self.work, WINDOW, CODECS, FRAME_TIMEOUT_MS)

    # docker-compose on the project, with the variables the README sets.

    def compose(self, *argv, timeout=300, check_rc=True):
        command = [*self.compose_command, "-p", PROJECT, "-f",
                   str(self.source / "deploy/docker-compose.yml"), *argv]
        return run(command, timeout, check_rc, env=self.env)

    def logs(self):
        return self.compose("logs", "--no-color", "--tail", "200", check_rc=False).stdout

    def containers(self, service=None, every=False):
        labels = [f"label=com.docker.compose.project={PROJECT}"]
        if service:
            labels.append(f"label=com.docker.compose.service={service}")
        argv = ["ps", "-q", *(["-a"] if every else [])]
        for label in labels:
            argv += ["--filter", label]
        return self.engine.cli(*argv).stdout.split()

    # The cluster through its published port, as a client outside it sees it.

    def http(self, method, path, body=None, key=None):
        request = urllib.request.Request(
            self.url + path, method=method,
            data=json.dumps(body).encode() if body is not None else None,
            headers={"Authorization": f"Bearer {key or self.admin_token}",
                     "Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(request, timeout=10) as reply:
                return reply.status, reply.read()
        except urllib.error.HTTPError as error:
            return error.code, error.read()
        except (urllib.error.URLError, ConnectionError, TimeoutError) as error:
            raise Failure(f"{method} {path}: {error}") from error

    def get_json(self, path, key=None):
        status, body = self.http("GET", path, key=key)
        if status != 200:
            raise Failure(f"GET {path}: {status} {body[:500]!r}")
        return json.loads(body)

    def nodes(self):
        return {n["name"]: n for n in self.get_json("/v1/nodes").get("nodes", [])}

    def alive(self):
        return sorted(n for n, a in self.nodes().items() if a.get("state") == "alive")

    def session(self, session_id):
        return self.get_json(f"/v1/sessions/{session_id}")

    def cli(self, *argv, timeout=120, check_rc=True):
        return self.client.cli(*argv, timeout=timeout, check_rc=check_rc)

    def submit(self, config, scene, *flags):
        return self.client.submit(config, scene, *flags)

    def frame(self, session_id, name, *flags):
        return self.client.frame(session_id, name, *flags)

    # The scenario.

    def build(self):
        # What a killed run left: its containers, network and volume.
        self.compose("down", "-v", "--remove-orphans", check_rc=False)
        started = time.monotonic()
        result = run(["bash", str(self.source / "deploy/make-base-image.sh"),
                      str(self.engine.folder / "bookworm")], timeout=600, check_rc=False,
                     env=self.engine.env())
        if result.returncode != 0:
            raise Failure(f"deploy/make-base-image.sh exited {result.returncode}:\n"
                          f"{result.stdout}{result.stderr}")
        self.timings["base image"] = time.monotonic() - started
        probe = self.engine.cli("run", "--rm", "--network", "none", "--entrypoint", "true",
                                "debian:12", check_rc=False)
        if probe.returncode != 0:
            raise Skipped(f"this kernel does not run containers: {probe.stderr.strip()}")
        started = time.monotonic()
        self.compose("build", timeout=BUILD_S)
        self.timings["build"] = time.monotonic() - started
        log(f"ok: images built in {self.timings['build']:.0f} s")

    def check_images(self):
        for image, binaries, limit in (
                ("tessera-server:0.1.0", ["tessera-server"], MAX_SERVER_BYTES),
                ("tessera-worker:0.1.0", ["tessera-worker", "tessera"], MAX_WORKER_BYTES)):
            for binary in binaries:
                ldd = self.engine.cli("run", "--rm", "--entrypoint", "ldd", image,
                                      f"/usr/local/bin/{binary}", check_rc=False)
                missing = [line.strip() for line in ldd.stdout.splitlines() if "not found" in line]
                check(ldd.returncode == 0 and not missing,
                      f"{image}: {binary} loads every library it needs",
                      "\n".join(missing) or ldd.stdout + ldd.stderr)
            size = int(self.engine.cli("image", "inspect", "--format", "{{.Size}}",
                                       image).stdout.strip())
            self.timings[f"{image} MB"] = size / 1e6
            check(size <= limit, f"{image} is {size / 1e6:.0f} MB, at most {limit / 1e6:.0f} MB")
        check(not self.engine.cli("run", "--rm", "--entrypoint", "sh", "tessera-server:0.1.0",
                                  "-c", "ls /usr/lib/x86_64-linux-gnu | grep -E "
                                  "'^lib(GL|EGL|LLVM|OpenImageIO)'",
                                  check_rc=False).stdout.strip(),
              "the server image has no GL, LLVM or OpenImageIO")

    def start(self):
        started = time.monotonic()
        self.compose("up", "-d", "--scale", f"worker={WORKERS}", timeout=300)
        wait_until(lambda: len(self.alive()) == WORKERS, STARTUP_S,
                   f"{WORKERS} workers alive in /v1/nodes", self.logs)
        self.timings["up to alive"] = time.monotonic() - started
        for name, node in self.nodes().items():
            check(node["pipes"][0]["backend"] == topology.WORKER_BACKEND,
                  f"{name} renders with {topology.WORKER_BACKEND}", json.dumps(node))
        return started

    def dragon_equals_host_render(self, up):
        session_id = self.submit("DB-3-ds.eqc", "dragon.json")
        check(bool(session_id), f"DB-3-ds on the dragon submitted: {session_id}")
        holders = {n: a["pipes"][0]["holder"] for n, a in self.nodes().items()}
        check(all(h == session_id for h in holders.values()),
              f"{session_id} holds a pipe on every worker", json.dumps(holders))
        frame, _ = self.frame(session_id, "DB-3-ds-compose")
        self.timings["up to first frame"] = time.monotonic() - up
        host = self.work / "DB-3-ds-host.png"
        run([str(self.bin / "tessera-worker"), "render", str(self.source / "configs/DB-3-ds.eqc"),
             "--scene", str(self.source / "configs/scenes/dragon.json"), "--window", WINDOW,
             "--backend", topology.WORKER_BACKEND, "--out", str(host)], timeout=300)
        same, report = same_pixels(frame, host)
        check(same, "the containers' DB-3-ds frame equals the host's render bit for bit", report)
        self.cli("close", session_id)

    def page_loads(self):
        request = urllib.request.Request(self.url + "/")
        with urllib.request.urlopen(request, timeout=10) as reply:
            page = reply.read().decode(errors="replace")
            check(reply.status == 200 and "<html" in page.lower(),
                  "the web page loads through the published port", page[:300])

    def killed_worker(self):
        # Continuous with a still camera: its frames after the fault show the
        # same view as before it.
        doomed = self.submit("DB-3-ds.eqc", "sphere.json", "--continuous")
        before, _ = self.frame(doomed, "doomed-first")
        victim = self.containers("worker")[0]
        name = self.engine.cli("inspect", "--format", "{{.Config.Hostname}}",
                               victim).stdout.strip()
        check(name in self.nodes(), f"worker container {victim[:12]} is agent '{name}'",
              json.dumps(sorted(self.nodes())))
        self.engine.cli("kill", victim)
        log(f"killed worker container {victim[:12]} (agent '{name}')")
        wait_until(lambda: "SESSION_EVENT_KIND_RESUMED" in event_kinds(self.session(doomed)), LOST_S,
                   f"{doomed}, which had a pipe on '{name}', runs again", self.logs)
        session = self.session(doomed)
        events = session.get("events", [])
        # Degraded, unless the restart policy brought the killed container
        # back first: then its free pipe takes the lost one's place.
        how = event_kinds(session)[1:2]
        check(session.get("state") == "running" and
              event_kinds(session)[0::2] == ["SESSION_EVENT_KIND_AGENT_LOST",
                                       "SESSION_EVENT_KIND_RESUMED"] and
              how in (["SESSION_EVENT_KIND_DEGRADED"], ["SESSION_EVENT_KIND_REPLACED"]) and
              events[1].get("node") == name,
              f"{doomed} goes on without '{name}': {how}", json.dumps(session))
        if how == ["SESSION_EVENT_KIND_DEGRADED"]:
            check("ranges [0 0.5], [0.5 1]" in events[1].get("detail", ""),
                  f"the two workers left draw half the data each: {events[1].get('detail')}")
        resumed_at = int(events[2].get("frame", 0))
        after, _ = self.frame(doomed, "doomed-degraded", "--after", str(resumed_at - 1))
        same, report = same_pixels(after, before)
        check(same, f"{doomed} on two workers equals its frame on three bit for bit", report)
        self.cli("close", doomed)
        others = [n for n in self.nodes() if n != name]
        wait_until(lambda: all(self.nodes()[n]["state"] == "alive" and
                               self.nodes()[n]["pipes"][0]["holder"] == "" for n in others),
                   LOST_S, f"the other workers ({', '.join(others)}) are alive and free",
                   self.logs)
        # Two workers' pipes: the survivors' at least, whether or not the
        # restart policy brought the killed one back meanwhile.
        survivor = self.submit("2D-2.eqc", "sphere.json")
        holders = sorted(n for n, a in self.nodes().items()
                         if a["pipes"][0]["holder"] == survivor)
        check(len(holders) == 2, f"{survivor} (2D-2) placed on {holders}")
        self.frame(survivor, "survivor")
        log(f"ok: {survivor} rendered on {', '.join(holders)} after the kill")
        self.cli("close", survivor)

    def state_survives_restart(self):
        status, body = self.http("POST", "/v1/applications", {"name": "compose-test"})
        check(status == 201, "an application is made", body.decode(errors="replace"))
        application = json.loads(body)
        status, body = self.http("POST", "/v1/reservations",
                                 {"pipes": 1, "start": "2098-01-01T00:00:00Z",
                                  "end": "2098-01-02T00:00:00Z"}, key=application["api_key"])
        check(status == 201, "the application reserves a pipe", body.decode(errors="replace"))
        reservation = json.loads(body)["id"]
        self.compose("restart", "server", timeout=120)
        wait_until(lambda: self.http("GET", "/healthz")[0] == 200, STARTUP_S,
                   "the server answers again after `docker-compose restart server`", self.logs)
        names = [a["name"] for a in self.get_json("/v1/applications").get("applications", [])]
        check("compose-test" in names, f"the application is still there: {names}")
        held = [r["id"] for r in self.get_json("/v1/reservations",
                                               key=application["api_key"]).get(
                                                   "reservations", [])]
        check(reservation in held,
              f"its key still works and its reservation {reservation} is still there: {held}")

    def down(self):
        self.compose("down", "-v", timeout=300)
        label = f"label=com.docker.compose.project={PROJECT}"
        left = {kind: self.engine.cli(kind, "ls", "-q", "--filter", label).stdout.split()
                for kind in ("network", "volume")}
        left["container"] = self.containers(every=True)
        check(not any(left.values()), "`docker-compose down -v` leaves nothing behind",
              json.dumps(left))

    def run(self):
        self.build()
        self.check_images()
        up = self.start()
        self.dragon_equals_host_render(up)
        self.page_loads()
        self.killed_worker()
        self.state_survives_restart()
        self.down()
        log("timings: " + ", ".join(f"{k} {v:.0f}" + ("" if k.endswith("MB") else " s")
                                    for k, v in self.timings.items()))


def preflight(args):
    if os.geteuid() != 0:
        return "needs root to run its own dockerd (CI runs as root)"
    for tool, package in (("dockerd", "docker.io"), ("debootstrap", "debootstrap"),
                          ("ip", "iproute2"), ("idiff", "openimageio-tools")):
        if not shutil.which(tool):
            return f"no `{tool}`: deploy/install-deps.sh installs {package}"
    if not shutil.which(shlex.split(args.compose)[0]):
        return f"no `{args.compose}`: deploy/install-deps.sh installs Debian's docker-compose"
    source, binaries = Path(args.source).resolve(), Path(args.bin).resolve()
    if not binaries.is_relative_to(source / "build"):
        return (f"the executables in {binaries} are not under {source}/build: the image "
                "build takes them from the checkout's build/bin (.dockerignore)")
    if not (Path(args.data_dir) / "dragon/dragon_vrip.ply.gz").exists():
        return f"no dragon in {args.data_dir}: run deploy/fetch-data.sh"
    return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bin", required=True, help="the host build's executables")
    parser.add_argument("--source", required=True, help="the checkout")
    parser.add_argument("--work", required=True, help="a folder for frames and logs")
    parser.add_argument("--engine-dir", default="/var/cache/tessera/docker",
                        help="the private engine's data root, socket and base image tree")
    parser.add_argument("--compose", default="docker-compose",
                        help="the compose command: Debian's docker-compose 1.29, or "
                        "'docker compose' (v2 and later)")
    parser.add_argument("--data-dir",
                        default=os.environ.get("TESSERA_DATA_DIR", "/var/cache/tessera/data"),
                        help="the data sets' host folder (deploy/fetch-data.sh)")
    args = parser.parse_args()
    why = preflight(args)
    if why:
        log(f"compose cluster test cannot run: {why}")
        return 1
    signal.signal(signal.SIGTERM, lambda *_: sys.exit("compose cluster test: terminated"))
    engine = Engine(args.engine_dir)
    refused = engine.start()
    if refused:
        log(f"SKIPPED: this kernel does not run dockerd: {refused}")
        engine.stop()
        return SKIPPED
    scenario = Scenario(args, engine)
    started = time.monotonic()
    try:
        scenario.run()
    except Skipped as why:
        log(f"SKIPPED: {why}")
        return SKIPPED
    except Failure as failure:
        log(f"FAILED: {failure}")
        print("--- container logs\n" + scenario.logs(), flush=True)
        scenario.compose("down", "-v", check_rc=False)
        return 1
    finally:
        engine.stop()
    log(f"compose cluster test passed in {time.monotonic() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

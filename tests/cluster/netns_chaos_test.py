#!/usr/bin/env python3
"""Chaos on a cluster of hosts: the server, four render workers (three
pipes each, the synthetic backend) and a client, each in its own network
namespace behind one switch. Three applications run a session each, every
window a size of its own: 2D-4 under the degrade policy, DB-3-ds and
1-window under replace, eight of the twelve pipes. Every 10 s for 60 s a
fault drawn from a seeded generator: a worker killed (SIGKILL, started
again 3 s later, as a supervisor would) or its link cut (and restored 3 s
later), and in one round the server itself killed and started again on its
state store.

The client watches every session's frames as they come. Asserted:
- no session fails, while free pipes are always left;
- after each fault, a session that had a pipe on the victim shows a frame
  of its recovery within 3 s when placed again, 2 s when degraded, and the
  server killed, every session shows a new frame within 3 s of its start;
- every frame delivered equals, pixel for pixel, the frame that one process
  renders of the decomposition the session ran for that frame number (its
  config_text: the config opened, or as degraded), and every decomposition
  renders the image of the config opened, so no part is missing, doubled
  or another session's; frame numbers only go up;
- nothing accepted is lost (applications, their keys, a reservation);
- the server's memory stays flat across the faults it served.

    netns_chaos_test.py --bin BUILD/bin --source CHECKOUT --work DIR [--seed N]

The seed (TESSERA_CHAOS_SEED, else a fixed one) is printed; giving it again
replays the faults.
"""

import argparse
import hashlib
import io
import json
import os
import random
import secrets
import shutil
import signal
import statistics
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

from PIL import Image

import topology
from harness import Failure, check, error_logs, log, run, wait_until
from netns import Cluster, preflight, remove_stale_namespaces

SUBNET = "10.77.0"
SERVER_ADDRESS = f"{SUBNET}.1"
CLIENT_ADDRESS = f"{SUBNET}.100"
WORKERS = {f"worker-{i}": f"{SUBNET}.{10 + i}" for i in (1, 2, 3, 4)}
PIPES = 3
BACKEND = "synthetic"
DEFAULT_SEED = 20261225
FAULTS = 6
PERIOD_S = 10
# How long a killed worker stays down and a cut link stays cut.
DOWN_S = 3
# From the fault to a frame of the session's recovery (issue: 3 s placed
# again, 2 s degraded) and, the server killed, from its start again to
# every session's next frame.
WITHIN_S = {"SESSION_EVENT_KIND_REPLACED": 3.0, "SESSION_EVENT_KIND_DEGRADED": 2.0}
SERVER_WITHIN_S = 3.0
# Waits that normally end within seconds, bounded for a loaded machine.
SETTLE_S = 30
# The server's RSS between the first round it served whole and its last.
# The loopback chaos test measured +2.8 and +3.9 MB over five faults.
MEMORY_GROWTH_BYTES = 6 << 20
# Lossless transfer, so that a frame can equal the one-process render.
CODECS = {"codec": "lz4", "depth_codec": "raw"}
TENANTS = [
    # application, config, window, policy
    ("viz-lab", "2D-4", (384, 320), "LOST_AGENT_POLICY_DEGRADE"),
    ("physics", "DB-3-ds", (352, 288), "LOST_AGENT_POLICY_REPLACE"),
    ("outreach", "1-window", (320, 256), "LOST_AGENT_POLICY_REPLACE"),
]
RECOVERED = tuple(WITHIN_S)


class Api:
    """The server's HTTP API as one caller (an application's key, or the
    admin token), from the namespace this process is in."""

    def __init__(self, url, key):
        self.url, self.key = url, key

    def call(self, method, path, body=None, timeout=10):
        """Status, headers and body; OSError where no answer came."""
        data = json.dumps(body).encode() if body is not None else None
        request = urllib.request.Request(self.url + path, data=data, method=method, headers={
            "Authorization": f"Bearer {self.key}", "Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(request, timeout=timeout) as reply:
                return reply.status, dict(reply.headers), reply.read()
        except urllib.error.HTTPError as error:
            return error.code, dict(error.headers), error.read()

    def json(self, method, path, body=None):
        try:
            status, _, reply = self.call(method, path, body)
        except OSError as error:
            raise Failure(f"{method} {path}: {error}") from error
        if status >= 300:
            raise Failure(f"{method} {path}: {status} {reply.decode(errors='replace')}")
        return json.loads(reply)


class Watcher(threading.Thread):
    """A client's view of one session: each newer frame as soon as there is
    one, with when it came. Through a server down it asks again."""

    def __init__(self, api, session_id):
        super().__init__(daemon=True)
        self.api, self.session_id = api, session_id
        self.stopping = threading.Event()
        self.lock = threading.Lock()
        self.frames = []  # (number, monotonic arrival, digest)
        self.images = {}  # digest: PNG bytes

    def run(self):
        last = None
        while not self.stopping.is_set():
            path = f"/v1/sessions/{self.session_id}/frame.png?timeout_ms=2000"
            if last is not None:
                path += f"&after={last}"
            try:
                status, headers, body = self.api.call("GET", path, timeout=5)
            except OSError:
                status = None
            if status != 200:
                time.sleep(0.05)
                continue
            arrived = time.monotonic()
            number = int(headers["Tessera-Frame"])
            digest = hashlib.sha256(body).hexdigest()
            with self.lock:
                self.frames.append((number, arrived, digest))
                self.images.setdefault(digest, body)
            last = number

    def seen(self):
        with self.lock:
            return list(self.frames)

    def last(self):
        with self.lock:
            return self.frames[-1] if self.frames else None


def pixels(png):
    image = Image.open(io.BytesIO(png) if isinstance(png, bytes) else png).convert("RGBA")
    return image.size, image.tobytes()


def rss_bytes(pid):
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise Failure(f"no VmRSS for process {pid}")


class Tenant:
    def __init__(self, application, config, window, policy):
        self.application, self.config, self.window, self.policy = (
            application, config, window, policy)
        self.api = None
        self.id = None
        self.watcher = None
        # (first frame number, config text) of each decomposition it ran.
        self.decompositions = []


class Chaos:
    def __init__(self, args, seed):
        self.source = Path(args.source)
        self.bin = Path(args.bin)
        self.work = Path(args.work)
        shutil.rmtree(self.work, ignore_errors=True)
        self.work.mkdir(parents=True)
        self.random = random.Random(seed)
        self.cluster = Cluster(args.bin, self.work)
        self.url = f"http://{SERVER_ADDRESS}:{topology.HTTP_PORT}"
        self.admin_token = secrets.token_hex(16)
        self.join_token = secrets.token_hex(32)
        self.admin = Api(self.url, self.admin_token)
        self.tenants = [Tenant(*t) for t in TENANTS]
        self.workers = {}
        self.server = None
        self.server_starts = 0
        # (server start, RSS) after each round it served whole.
        self.memory = []
        # Per fault: what it was, when, and each recovery it called for:
        # (tenant, event kind, first frame number of the recovery).
        self.faults = []
        self.references = {}  # (config text, window): reference pixels

    def logs(self):
        return error_logs(self.work, 3000)

    # The cluster.

    def build_network(self):
        self.cluster.build({"server": SERVER_ADDRESS, **WORKERS, "client": CLIENT_ADDRESS})
        self.cluster.enter("client")
        log("ok: this driver is the client host")

    def start_server(self):
        self.server_starts += 1
        argv = [str(self.bin / "tessera-server"),
                *topology.server_args(SERVER_ADDRESS, SERVER_ADDRESS),
                "--data", str(self.work / "state")]
        self.server = self.cluster.start(
            "server", f"server-{self.server_starts}", argv,
            {"TESSERA_ADMIN_TOKEN": self.admin_token, "TESSERA_JOIN_TOKEN": self.join_token})
        return time.monotonic()

    def start_worker(self, name):
        argv = [str(self.bin / "tessera-worker"),
                *topology.worker_args(SERVER_ADDRESS, name, WORKERS[name], BACKEND, PIPES)]
        self.workers[name] = self.cluster.start(name, name, argv,
                                                {"TESSERA_JOIN_TOKEN": self.join_token})

    def nodes(self):
        return {n["name"]: n for n in self.admin.json("GET", "/v1/nodes").get("nodes", [])}

    def all_alive(self):
        nodes = self.nodes()
        return all(nodes.get(w, {}).get("state") == "alive" for w in WORKERS)

    def holders(self):
        """Per session id, the workers that hold a pipe of it."""
        out = {}
        for name, node in self.nodes().items():
            if node.get("state") != "alive":
                continue
            for pipe in node.get("pipes", []):
                if pipe.get("holder"):
                    out.setdefault(pipe["holder"], set()).add(name)
        return out

    def session(self, tenant):
        return tenant.api.json("GET", f"/v1/sessions/{tenant.id}")

    # Reference images: one process renders the decomposition, once the
    # faults are over (not on the CPU the cluster recovers with).

    def reference(self, config_text, window):
        key = (config_text, window)
        if key not in self.references:
            n = len(self.references)
            config = self.work / f"reference-{n}.eqc"
            config.write_text(config_text)
            out = self.work / f"reference-{n}.png"
            run([str(self.bin / "tessera-worker"), "render", str(config),
                 "--scene", str(self.source / "configs/scenes/sphere.json"),
                 "--window", f"{window[0]}x{window[1]}", "--backend", BACKEND,
                 "--out", str(out)])
            self.references[key] = pixels(out)
        return self.references[key]

    def note_decomposition(self, tenant, first_frame):
        text = self.session(tenant).get("config_text", "")
        if not tenant.decompositions or tenant.decompositions[-1][1] != text:
            tenant.decompositions.append((first_frame, text))

    # The scenario.

    def start(self):
        self.start_server()
        wait_until(lambda: "http: " in (self.work / "server-1.out").read_text(), SETTLE_S,
                   "the server listens", self.logs)
        for name in WORKERS:
            self.start_worker(name)
        wait_until(self.all_alive, SETTLE_S, "four workers joined, three pipes each", self.logs)
        for t in self.tenants:
            created = self.admin.json("POST", "/v1/applications", {"name": t.application})
            t.api = Api(self.url, created["api_key"])
            session = t.api.json("POST", "/v1/sessions", {
                "config": t.config, "scene": "sphere", "width": t.window[0],
                "height": t.window[1], "continuous": True, "on_lost_agent": t.policy, **CODECS})
            t.id = session["id"]
            t.watcher = Watcher(t.api, t.id)
            t.watcher.start()
            log(f"ok: {t.application} opened {t.id}: {t.config} at "
                f"{t.window[0]}x{t.window[1]}, {t.policy}")
        # An accepted reservation, which no fault may lose.
        later = time.time() + 3600
        stamp = lambda s: time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(s))
        self.reservation = self.tenants[1].api.json("POST", "/v1/reservations", {
            "pipes": 1, "start": stamp(later), "end": stamp(later + 3600)})["id"]
        for t in self.tenants:
            wait_until(lambda: t.watcher.last() is not None, SETTLE_S,
                       f"{t.application}'s first frame", self.logs)
            self.note_decomposition(t, 0)
        held = self.holders()
        check(all(len(held.get(t.id, ())) >= 1 for t in self.tenants) and
              sum(len(n) for n in held.values()) >= 6,
              f"the sessions hold pipes on the workers: "
              f"{ {t.application: sorted(held.get(t.id, ())) for t in self.tenants} }")

    def new_events(self, tenant, known):
        return self.session(tenant).get("events", [])[known:]

    def fault(self, round_number, server_round):
        before = {t.id: len(self.session(t).get("events", [])) for t in self.tenants}
        held = self.holders()
        last = {t.id: (t.watcher.last() or (-1,))[0] for t in self.tenants}
        if round_number == server_round:
            log(f"round {round_number}: kill the server, start it again")
            at = time.monotonic()
            self.server.kill()
            self.server.wait()
            started = self.start_server()
            self.faults.append({"round": round_number, "what": "server", "at": started,
                                "last": last})
            wait_until(self.all_alive, SETTLE_S, "the workers joined the new server", self.logs)
            wait_until(lambda: all(self.session(t).get("state") == "running"
                                   for t in self.tenants), SETTLE_S,
                       "the sessions resumed from the state store", self.logs)
            log(f"server down for {started - at:.3f} s")
            return
        # A worker that serves a session, where any does.
        victim = self.random.choice(sorted(set().union(*held.values())) or sorted(WORKERS))
        how = self.random.choice(["kill", "cut"])
        hit = [t for t in self.tenants if victim in held.get(t.id, ())]
        log(f"round {round_number}: {how} {victim}, which holds pipes of "
            f"{[t.application for t in hit]}")
        at = time.monotonic()
        if how == "kill":
            self.workers[victim].send_signal(signal.SIGKILL)
            self.workers[victim].wait()
        else:
            self.cluster.cut(victim)
        fault = {"round": round_number, "what": f"{how} {victim}", "at": at, "last": last,
                 "recoveries": []}
        self.faults.append(fault)
        for t in hit:
            def recovered():
                events = self.new_events(t, before[t.id])
                kinds = [e.get("kind") for e in events]
                return "SESSION_EVENT_KIND_RESUMED" in kinds and any(
                    e.get("kind") in RECOVERED and e.get("node") == victim for e in events)
            wait_until(recovered, SETTLE_S, f"{t.application} recovered from the {how}",
                       self.logs)
            events = self.new_events(t, before[t.id])
            recovery = [e for e in events if e.get("kind") in RECOVERED and
                        e.get("node") == victim][0]
            first = int(recovery.get("frame", 0))
            fault["recoveries"].append((t, recovery["kind"], first))
            self.note_decomposition(t, first)
        self.check_running(round_number)
        time.sleep(max(0, at + DOWN_S - time.monotonic()))
        if how == "kill":
            self.start_worker(victim)
        else:
            self.cluster.restore(victim)
        wait_until(self.all_alive, SETTLE_S, f"{victim} is back", self.logs)

    def check_running(self, round_number):
        for t in self.tenants:
            session = self.session(t)
            check(session.get("state") == "running",
                  f"round {round_number}: {t.application} is running",
                  json.dumps(session)[:2000] + self.logs())

    def run(self):
        self.build_network()
        self.start()
        server_round = self.random.randrange(2, FAULTS + 1)
        began = time.monotonic()
        for round_number in range(1, FAULTS + 1):
            time.sleep(max(0, began + round_number * PERIOD_S - time.monotonic()))
            self.fault(round_number, server_round)
            self.memory.append((self.server_starts, rss_bytes(self.server.pid)))
        # Frames after the last fault, then the watchers stop.
        time.sleep(2)
        for t in self.tenants:
            t.watcher.stopping.set()
        for t in self.tenants:
            t.watcher.join(10)
        self.check_times()
        self.check_frames()
        self.check_memory()
        self.check_nothing_lost()

    # What the client saw.

    def first_frame(self, tenant, number_from, after):
        """The first frame numbered number_from or later that came after
        `after`: (number, arrival), or None."""
        for number, arrived, _ in tenant.watcher.seen():
            if number >= number_from and arrived >= after:
                return number, arrived
        return None

    def check_times(self):
        times = {kind: [] for kind in WITHIN_S}
        for fault in self.faults:
            if fault["what"] == "server":
                for t in self.tenants:
                    got = self.first_frame(t, fault["last"][t.id] + 1, fault["at"])
                    check(got is not None and got[1] - fault["at"] <= SERVER_WITHIN_S,
                          f"round {fault['round']}: {t.application}'s frame "
                          f"{got and got[0]} {got and got[1] - fault['at']:.3f} s after the "
                          f"server started again, within {SERVER_WITHIN_S} s")
                continue
            for t, kind, first in fault["recoveries"]:
                got = self.first_frame(t, first, fault["at"])
                took = got[1] - fault["at"] if got else float("inf")
                times[kind].append(took)
                check(took <= WITHIN_S[kind],
                      f"round {fault['round']} ({fault['what']}): {t.application} "
                      f"{kind.rsplit('_', 1)[-1].lower()}, frame {got and got[0]} "
                      f"{took:.3f} s after the fault, within {WITHIN_S[kind]} s")
        for kind, seconds in times.items():
            if seconds:
                log(f"fault to next frame, {kind.rsplit('_', 1)[-1].lower()}: "
                    f"{len(seconds)} recoveries, median {statistics.median(seconds):.3f} s, "
                    f"most {max(seconds):.3f} s")

    def check_frames(self):
        for t in self.tenants:
            # The synthetic backend's pixels do not depend on the tiling or
            # the data ranges that draw them: a decomposition that leaves
            # out or doubles a share renders another image than the config
            # opened, in one process as in the cluster.
            whole = self.reference(t.decompositions[0][1], t.window)
            for first, text in t.decompositions[1:]:
                if self.reference(text, t.window) != whole:
                    path = self.work / f"{t.application}-from-frame-{first}.eqc"
                    path.write_text(text)
                    raise Failure(f"{t.application}: the decomposition it ran from frame {first} "
                                  f"({path}) does not draw the whole picture")
            seen = t.watcher.seen()
            numbers = [n for n, _, _ in seen]
            check(all(a < b for a, b in zip(numbers, numbers[1:])),
                  f"{t.application}: frame numbers only go up ({len(numbers)} frames, "
                  f"{numbers[0]} to {numbers[-1]})")
            compared = {}
            for number, _, digest in seen:
                text = [text for first, text in t.decompositions if first <= number][-1]
                key = (digest, text)
                if key not in compared:
                    compared[key] = pixels(t.watcher.images[digest]) == \
                        self.reference(text, t.window)
                if not compared[key]:
                    path = self.work / f"{t.application}-frame-{number}.png"
                    path.write_bytes(t.watcher.images[digest])
                    raise Failure(f"{t.application}: frame {number} ({path}) is not the "
                                  f"one-process render of the decomposition it ran "
                                  f"({len(t.decompositions)} so far)")
            check(True, f"{t.application}: all {len(seen)} frames equal the one-process "
                        f"render of their decomposition, bit for bit "
                        f"({len(t.decompositions)} decomposition(s), "
                        f"{len({digest for digest, _ in compared})} distinct image(s))")

    def check_memory(self):
        for start in sorted({s for s, _ in self.memory}):
            served = [rss for s, rss in self.memory if s == start]
            if len(served) < 3:
                continue
            growth = served[-1] - served[0]
            check(growth < MEMORY_GROWTH_BYTES,
                  f"server {start}'s memory over {len(served) - 1} faults: "
                  f"{served[0] / 2**20:.1f} to {served[-1] / 2**20:.1f} MiB, "
                  f"below +{MEMORY_GROWTH_BYTES >> 20} MiB")

    def check_nothing_lost(self):
        listed = self.admin.json("GET", "/v1/applications").get("applications", [])
        check(sorted(a["name"] for a in listed) == sorted(t.application for t in self.tenants),
              "the applications stand", json.dumps(listed))
        for t in self.tenants:
            self.session(t)
        check(True, "each application's key still opens its session")
        reservations = self.tenants[1].api.json("GET", "/v1/reservations")
        check(any(r.get("id") == self.reservation for r in reservations.get("reservations", [])),
              f"reservation {self.reservation} stands", json.dumps(reservations))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bin", required=True, help="the folder of tessera-server and "
                        "tessera-worker")
    parser.add_argument("--source", required=True, help="the checkout (configs/)")
    parser.add_argument("--work", required=True, help="a folder for logs and frames")
    parser.add_argument("--seed", type=int,
                        default=int(os.environ.get("TESSERA_CHAOS_SEED", DEFAULT_SEED)))
    args = parser.parse_args()
    why = preflight()
    if why:
        log(f"netns chaos test cannot run: {why}")
        return 1
    log(f"chaos seed {args.seed} (--seed or TESSERA_CHAOS_SEED replays it)")
    signal.signal(signal.SIGTERM, lambda *_: sys.exit("netns chaos test: terminated"))
    remove_stale_namespaces()
    chaos = Chaos(args, args.seed)
    started = time.monotonic()
    try:
        chaos.run()
    except Failure as failure:
        log(f"FAILED (seed {args.seed}): {failure}")
        return 1
    finally:
        for t in chaos.tenants:
            if t.watcher:
                t.watcher.stopping.set()
        chaos.cluster.close()
    log(f"netns chaos test passed in {time.monotonic() - started:.0f} s (seed {args.seed})")
    return 0


if __name__ == "__main__":
    sys.exit(main())

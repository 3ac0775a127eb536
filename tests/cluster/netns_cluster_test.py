#!/usr/bin/env python3
"""Tessera on several hosts: the server, three render workers and a client,
each in its own network namespace, linked through a bridge in a sixth one;
every process binds and advertises only its namespace's address.

A DB direct-send session and a 2D session render across the three workers
and their final images equal, pixel for pixel, what one process renders in
place. Then one worker's link is cut: the server reports that node lost,
and the 2D session on it, with no free pipe to be placed again on, goes on
degraded on its other worker alone, which draws the whole window: the image
of one window, pixel for pixel; a session on another worker goes on
rendering new frames.

Needs root and `ip netns` (iproute2); netns.py makes and removes the hosts.

    netns_cluster_test.py --bin BUILD/bin --source CHECKOUT --work DIR
"""

import argparse
import json
import re
import secrets
import shutil
import signal
import sys
import time
from pathlib import Path

import topology
from netns import Cluster, preflight, remove_stale_namespaces
from harness import (Client, Failure, check, error_logs, event_kinds, log, run, same_pixels,
                     wait_until)

SUBNET = "10.77.0"
SERVER_ADDRESS = f"{SUBNET}.1"
CLIENT_ADDRESS = f"{SUBNET}.100"
WORKERS = {f"worker-{i}": f"{SUBNET}.{10 + i}" for i in (1, 2, 3)}
WINDOW = "320x256"
# Lossless transfer, so the distributed frame can equal the in-place one.
CODECS = ["--codec", "lz4", "--depth-codec", "raw"]
# A cut link shows after 10 s of silence (the default is 3): on a loaded 2-core
# machine a process starved of CPU for seconds is slow, not lost.
HEARTBEAT_ARGS = ["--heartbeat-interval-ms", "500", "--heartbeat-timeout-ms", "10000"]
# Starting a worker (VTK, a GL context probe) and loading the dragon take
# seconds each on a loaded 2-core machine; these bound waits that normally
# end well within them.
STARTUP_S = 60
FRAME_TIMEOUT_MS = 60000
LOST_S = 30


class Scenario:
    def __init__(self, args):
        self.source = Path(args.source)
        self.work = Path(args.work)
        shutil.rmtree(self.work, ignore_errors=True)
        self.work.mkdir(parents=True)
        self.cluster = Cluster(args.bin, self.work)
        self.bin = Path(args.bin)
        self.endpoint = f"tcp://{SERVER_ADDRESS}:{topology.WORKERS_PORT}"
        self.url = f"http://{SERVER_ADDRESS}:{topology.HTTP_PORT}"
        # The HTTP API's admin and the agents' join token, as the
        # deployments pass them (environment variables).
        self.admin_token = secrets.token_hex(16)
        self.join_token = secrets.token_hex(32)
        self.client = Client(
            lambda argv, timeout, check_rc: self.cluster.exec("client", argv, timeout, check_rc),
            self.bin / "tessera", self.url, self.admin_token, self.source, self.work, WINDOW,
            CODECS, FRAME_TIMEOUT_MS, self.logs)

    def text(self, tag):
        path = self.work / tag
        return path.read_text(errors="replace") if path.exists() else ""

    def logs(self):
        return error_logs(self.work)

    # The client host's view of the server: the `tessera` CLI and the HTTP
    # API, both with the admin token.

    def cli(self, *argv, timeout=120, check_rc=True):
        return self.client.cli(*argv, timeout=timeout, check_rc=check_rc)

    def agents(self):
        reply = self.cli("status", "--json", "--timeout-ms", "10000")
        return {n["name"]: n for n in json.loads(reply.stdout).get("nodes", [])}

    def alive(self):
        return [n for n, a in self.agents().items() if a.get("state") == "alive"]

    def session(self, session_id):
        reply = self.cli("sessions", "--json")
        for info in json.loads(reply.stdout).get("sessions", []):
            if info.get("id") == session_id:
                return info
        raise Failure(f"session {session_id} is not listed: {reply.stdout}")

    def http_get(self, path):
        """The status and JSON body of GET path on the server's HTTP API."""
        fetch = ("import sys, urllib.error, urllib.request\n"
                 "request = urllib.request.Request(sys.argv[1], headers={\n"
                 "    'Authorization': 'Bearer ' + sys.argv[2]})\n"
                 "try:\n"
                 "    r = urllib.request.urlopen(request, timeout=10)\n"
                 "    print(r.status); print(r.read().decode())\n"
                 "except urllib.error.HTTPError as e:\n"
                 "    print(e.code); print(e.read().decode())\n")
        reply = self.cluster.exec("client", [sys.executable, "-c", fetch, self.url + path,
                                             self.admin_token])
        status, _, body = reply.stdout.partition("\n")
        return int(status), json.loads(body)

    def submit(self, config, scene, *flags):
        return self.client.submit(config, scene, *flags)

    def frame(self, session_id, name, *flags):
        return self.client.frame(session_id, name, *flags)

    def render_in_place(self, config, scene):
        log(f"rendering {config} in place")
        path = self.work / f"{Path(config).stem}-in-place.png"
        run([str(self.bin / "tessera-worker"), "render", str(self.source / "configs" / config),
             "--scene", str(self.source / "configs/scenes" / scene), "--window", WINDOW,
             "--backend", topology.WORKER_BACKEND, "--out", str(path)])
        return path

    # The scenario.

    def build_network(self):
        self.cluster.build({"server": SERVER_ADDRESS, **WORKERS, "client": CLIENT_ADDRESS})

    def start_cluster(self):
        server = [str(self.bin / "tessera-server"),
                  *topology.server_args(SERVER_ADDRESS, SERVER_ADDRESS), *HEARTBEAT_ARGS]
        self.cluster.start("server", "server", server, {"TESSERA_ADMIN_TOKEN": self.admin_token,
                                                        "TESSERA_JOIN_TOKEN": self.join_token})
        wait_until(lambda: "http: " in self.text("server.out"), STARTUP_S,
                   "the server listens on its namespace's address", self.logs)
        check(self.text("server.out").startswith(f"workers: {self.endpoint}\n"),
              f"the server says where agents join: {self.endpoint}", self.text("server.out"))
        for worker, address in WORKERS.items():
            argv = [str(self.bin / "tessera-worker"),
                    *topology.worker_args(SERVER_ADDRESS, worker, address)]
            self.cluster.start(worker, worker, argv, {"TESSERA_JOIN_TOKEN": self.join_token})
        # A worker without the token, on the client host, joins nothing.
        rogue = [str(self.bin / "tessera-worker"),
                 *topology.worker_args(SERVER_ADDRESS, "rogue", CLIENT_ADDRESS)]
        self.cluster.start("client", "rogue", rogue, {"TESSERA_JOIN_TOKEN": "not-the-token"})
        wait_until(lambda: sorted(self.alive()) == sorted(WORKERS), STARTUP_S,
                   "three workers joined from their own namespaces", self.logs)
        check("rogue" not in self.agents(), "a worker without the join token is never listed",
              json.dumps(self.agents()))
        for name, agent in self.agents().items():
            backend = agent["pipes"][0]["backend"]
            check(backend == topology.WORKER_BACKEND,
                  f"{name} renders with {topology.WORKER_BACKEND}", json.dumps(agent))
        status, health = self.http_get("/healthz")
        check(status == 200 and health.get("status") == "serving",
              "GET /healthz from the client host", json.dumps(health))

    def distributed_equals_in_place(self, config, scene):
        session_id = self.submit(config, scene)
        check(bool(session_id), f"{config} submitted from the client host")
        holders = {n: a["pipes"][0]["holder"] for n, a in self.agents().items()}
        check(all(h == session_id for h in holders.values()),
              f"{session_id} ({config}) holds a pipe on every worker", json.dumps(holders))
        distributed, _ = self.frame(session_id, Path(config).stem + "-distributed")
        in_place = self.render_in_place(config, scene)
        same, report = same_pixels(distributed, in_place)
        check(same, f"{config} across three hosts equals the in-place render bit for bit",
              report + self.logs())
        status, stats = self.http_get(f"/v1/sessions/{session_id}/stats")
        last = (stats.get("frames") or [{}])[-1]
        check(status == 200 and int(last.get("bytes", 0)) > 0,
              f"{config}'s output frames crossed the network", json.dumps(stats))
        self.cli("close", session_id)

    def lost_worker(self):
        # Whichever workers placement picks, the one-window session takes
        # one and 2D-2 the other two.
        survivor = self.submit("1-window.eqc", "sphere.json", "--continuous", "--orbit", "5")
        self.frame(survivor, "survivor-first")
        # Continuous with a still camera: its frames after the fault show the
        # same view as before it.
        doomed = self.submit("2D-2.eqc", "sphere.json", "--continuous")
        self.frame(doomed, "doomed-first")
        holders = {n: a["pipes"][0]["holder"] for n, a in self.agents().items()}
        on_doomed = sorted(n for n, h in holders.items() if h == doomed)
        on_survivor = [n for n, h in holders.items() if h == survivor]
        check(len(on_doomed) == 2 and len(on_survivor) == 1,
              f"{survivor} (1-window) and {doomed} (2D-2) on different workers",
              json.dumps(holders))
        victim, bystander = on_doomed[-1], on_doomed[0]

        self.cluster.cut(victim)
        log(f"cut {victim}'s link")
        wait_until(lambda: self.agents().get(victim, {}).get("state") == "lost",
                   LOST_S, f"`tessera status` reports {victim} lost", self.logs)
        # No pipe is free: the session goes on without the lost node.
        wait_until(lambda: "SESSION_EVENT_KIND_RESUMED" in event_kinds(self.session(doomed)), LOST_S,
                   f"{doomed}, which had a pipe on {victim}, runs again", self.logs)
        session = self.session(doomed)
        events = session.get("events", [])
        check(session.get("state") == "running" and event_kinds(session) == [
            "SESSION_EVENT_KIND_AGENT_LOST", "SESSION_EVENT_KIND_DEGRADED",
            "SESSION_EVENT_KIND_RESUMED"] and events[1].get("node") == victim,
              f"{doomed} degraded without {victim}", json.dumps(session))
        check(f"agent '{victim}'" in events[0].get("detail", "") and
              "lost" in events[0].get("detail", ""),
              f"{doomed}'s events name the lost node: {events[0].get('detail')}")
        status, nodes = self.http_get("/v1/nodes")
        states = dict(sorted((n["name"], n["state"]) for n in nodes.get("nodes", [])))
        check(status == 200 and states.get(victim) == "lost" and
              all(states.get(n) == "alive" for n in WORKERS if n != victim),
              f"GET /v1/nodes: {states}", json.dumps(nodes))
        check(self.agents()[bystander]["pipes"][0]["holder"] == doomed,
              f"{doomed} runs on {bystander} alone", json.dumps(self.agents()))
        resumed_at = int(events[2].get("frame", 0))
        degraded, said = self.frame(doomed, "doomed-degraded", "--after", str(resumed_at - 1))
        same, report = same_pixels(degraded, self.render_in_place("1-window.eqc", "sphere.json"))
        check(same, f"{doomed} degraded on {bystander} equals one window's render bit for bit "
              f"({said.strip()})", report + self.logs())

        # A frame numbered after one that came once the failure showed was
        # rendered after the cut.
        _, said = self.frame(survivor, "survivor-at-failure")
        before = int(re.search(r"frame (\d+)", said).group(1))
        _, said = self.frame(survivor, "survivor-after", "--after", str(before))
        after = int(re.search(r"frame (\d+)", said).group(1))
        check(after > before, f"{survivor} on {on_survivor[0]} goes on: frame {after} "
              f"after frame {before}", said)
        check(self.session(survivor).get("state") == "running",
              f"{survivor} is still running")

    def run(self):
        self.build_network()
        self.start_cluster()
        self.distributed_equals_in_place("DB-3-ds.eqc", "dragon.json")
        self.distributed_equals_in_place("2D-3.eqc", "sphere.json")
        self.lost_worker()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bin", required=True, help="the folder of tessera-server, "
                        "tessera-worker and tessera")
    parser.add_argument("--source", required=True, help="the checkout (configs/)")
    parser.add_argument("--work", required=True, help="a folder for logs and frames")
    args = parser.parse_args()
    why = preflight()
    if why:
        log(f"netns cluster test cannot run: {why}")
        return 1
    # An interrupted run (SIGTERM) cleans up as a failed one does.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit("netns cluster test: terminated"))
    remove_stale_namespaces()
    scenario = Scenario(args)
    started = time.monotonic()
    try:
        scenario.run()
    except Failure as failure:
        log(f"FAILED: {failure}")
        return 1
    finally:
        scenario.cluster.close()
    log(f"netns cluster test passed in {time.monotonic() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

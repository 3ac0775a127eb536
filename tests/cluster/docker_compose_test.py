#!/usr/bin/env python3
"""deploy/docker-compose.yml, checked offline: Debian's docker-compose 1.29
accepts it and refuses copies with a misspelt key or a value of the wrong
type, and the services it runs are the topology that netns_cluster_test.py
runs (tests/cluster/topology.py): the same ports, server arguments, join
address, worker arguments and backend, built from stages deploy/Dockerfile has.

    docker_compose_test.py --source CHECKOUT --work DIR
"""

import argparse
import os
import re
import shlex
import subprocess
import sys
import unittest
from pathlib import Path

import yaml

import topology

SOURCE = Path(".")
WORK = Path(".")
# The file refuses to resolve without an admin token; any value will do here.
ENVIRONMENT = dict(os.environ, TESSERA_ADMIN_TOKEN="compose-check-token",
                   TESSERA_JOIN_TOKEN="compose-check-join-token")
for variable in ("TESSERA_HTTP_PORT", "TESSERA_GRPC_PORT", "TESSERA_DATA_DIR", "TESSERA_BINARIES"):
    ENVIRONMENT.pop(variable, None)
DATA_SETS = topology.DATA_SETS


def compose_config(path, env=None):
    """docker-compose's exit code, its resolved YAML and its error text. The
    project folder is deploy/ wherever the file is, so `build: ..` of a copy
    resolves as the original's does."""
    result = subprocess.run(["docker-compose", "--project-directory", str(SOURCE / "deploy"),
                             "-f", str(path), "config"], capture_output=True, text=True,
                            env=env or ENVIRONMENT)
    return result.returncode, result.stdout, result.stderr


def broken_copy(name, edit):
    """A copy of the file with one edit, which must change it."""
    text = (SOURCE / "deploy/docker-compose.yml").read_text()
    changed = edit(text)
    assert changed != text, f"{name}: the edit found nothing to change"
    path = WORK / f"docker-compose.{name}.yml"
    path.write_text(changed)
    return path


class DockerCompose(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rc, out, err = compose_config(SOURCE / "deploy/docker-compose.yml")
        if rc != 0:
            raise AssertionError(f"docker-compose config exited {rc}: {err}")
        cls.resolved = yaml.safe_load(out)
        cls.services = cls.resolved["services"]

    def test_has_a_server_and_a_scalable_worker(self):
        self.assertEqual(sorted(self.services), ["server", "worker"])
        for name in ("container_name", "hostname"):
            # Either would make `--scale worker=N` collide.
            self.assertNotIn(name, self.services["worker"])
        self.assertNotIn("ports", self.services["worker"], "workers are reached on the network")

    def test_server_runs_the_topology_s_server_with_its_state_on_a_volume(self):
        server = self.services["server"]
        self.assertEqual(server["command"],
                         topology.server_args("0.0.0.0", "server") + topology.DATA_ARGS)
        self.assertEqual(server["ports"], [
            {"published": topology.HTTP_PORT, "target": topology.HTTP_PORT},
            {"published": topology.GRPC_PORT, "target": topology.GRPC_PORT}])
        self.assertIn(f"tessera-data:{topology.DATA_DIR}:rw", server["volumes"])
        self.assertIn("tessera-data", self.resolved["volumes"])
        self.assertEqual(server["environment"]["TESSERA_ADMIN_TOKEN"], "compose-check-token")
        probe = server["healthcheck"]["test"]
        self.assertEqual(probe[0], "CMD")
        self.assertEqual(probe[-1], f"http://127.0.0.1:{topology.HTTP_PORT}/healthz")

    def test_server_and_workers_read_the_host_s_data_folder_read_only(self):
        for name in ("server", "worker"):
            self.assertIn(f"{DATA_SETS}:{DATA_SETS}:ro", self.services[name]["volumes"], name)
        env = dict(ENVIRONMENT, TESSERA_DATA_DIR="/srv/tessera-data")
        rc, out, err = compose_config(SOURCE / "deploy/docker-compose.yml", env)
        self.assertEqual(rc, 0, err)
        for name, service in yaml.safe_load(out)["services"].items():
            self.assertIn(f"/srv/tessera-data:{DATA_SETS}:ro", service["volumes"], name)

    def test_images_build_from_host_executables_when_asked(self):
        for name in ("server", "worker"):
            self.assertEqual(self.services[name]["build"]["args"], {"TESSERA_BINARIES": ""})
        env = dict(ENVIRONMENT, TESSERA_BINARIES="build/bin")
        rc, out, err = compose_config(SOURCE / "deploy/docker-compose.yml", env)
        self.assertEqual(rc, 0, err)
        for name, service in yaml.safe_load(out)["services"].items():
            self.assertEqual(service["build"]["args"], {"TESSERA_BINARIES": "build/bin"}, name)

    def test_server_refuses_to_start_without_an_admin_token(self):
        env = dict(ENVIRONMENT)
        env.pop("TESSERA_ADMIN_TOKEN")
        rc, _, err = compose_config(SOURCE / "deploy/docker-compose.yml", env)
        self.assertNotEqual(rc, 0)
        self.assertIn("set TESSERA_ADMIN_TOKEN", err)

    def test_worker_joins_the_server_as_the_topology_s_worker(self):
        worker = self.services["worker"]
        self.assertEqual(worker["entrypoint"], ["/bin/sh", "-c"])
        self.assertEqual(len(worker["command"]), 1)
        # `$$` is compose's literal `$`: the shell sees `$(hostname)`.
        words = shlex.split(worker["command"][0].replace("$$", "$"))
        self.assertEqual(words[:2], ["exec", "tessera-worker"])
        self.assertEqual(words[2:], topology.worker_args("server", "$(hostname)",
                                                         "$(hostname -i)"))
        self.assertEqual(worker["depends_on"], {"server": {"condition": "service_healthy"}})
        probe = worker["healthcheck"]["test"]
        self.assertEqual(probe[0], "CMD-SHELL")
        self.assertEqual(probe[1], "kill -0 1")
        self.assertEqual(worker["environment"]["TESSERA_JOIN_TOKEN"], "compose-check-join-token")

    def test_server_and_workers_refuse_to_start_without_a_join_token(self):
        env = dict(ENVIRONMENT)
        env.pop("TESSERA_JOIN_TOKEN")
        rc, _, err = compose_config(SOURCE / "deploy/docker-compose.yml", env)
        self.assertNotEqual(rc, 0)
        self.assertIn("set TESSERA_JOIN_TOKEN", err)

    def test_images_come_from_stages_of_the_dockerfile(self):
        dockerfile = (SOURCE / "deploy/Dockerfile").read_text()
        # Each stage's text, from its FROM line to the next.
        parts = re.split(r"^FROM\s+\S+\s+AS\s+(\S+)\s*$", dockerfile, flags=re.M | re.I)
        stages = dict(zip(parts[1::2], parts[2::2]))
        for name, binary in (("server", "tessera-server"), ("worker", "tessera-worker")):
            build = self.services[name]["build"]
            self.assertEqual(Path(build["context"]).resolve(), SOURCE.resolve())
            self.assertEqual(build["dockerfile"], "deploy/Dockerfile")
            stage = stages[build["target"]]
            self.assertRegex(stage, rf'(?m)^ENTRYPOINT \["{binary}"', f"stage {build['target']}")
            self.assertRegex(stage, r"(?m)^USER tessera$", f"stage {build['target']}")

    def assert_refused(self, name, edit, complaint):
        rc, _, err = compose_config(broken_copy(name, edit))
        self.assertNotEqual(rc, 0, f"docker-compose accepted the {name} copy")
        self.assertRegex(err, complaint)

    def test_a_misspelt_key_is_refused(self):
        self.assert_refused(
            "misspelt", lambda t: t.replace("    healthcheck:\n", "    helthcheck:\n", 1),
            r"helthcheck")

    def test_a_value_of_the_wrong_type_is_refused(self):
        self.assert_refused("wrong-type",
                            lambda t: re.sub(r"    ports:\n      - .*\n", "    ports: 8080\n", t),
                            r"ports")


def main():
    global SOURCE, WORK
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source", required=True)
    parser.add_argument("--work", required=True)
    args, rest = parser.parse_known_args()
    SOURCE, WORK = Path(args.source), Path(args.work)
    WORK.mkdir(parents=True, exist_ok=True)
    unittest.main(argv=[sys.argv[0], "-v", *rest])


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""deploy/kubernetes/, checked offline: kustomize renders the base and the
GPU overlay, kubeconform in strict mode accepts every resource against
Kubernetes' own JSON schemas and refuses copies with a misspelt field or a
value of the wrong type, and the pods run the topology that
netns_cluster_test.py runs (tests/cluster/topology.py).

The tools are the ones deploy/install-deps.sh installs under
$TESSERA_TOOLS_DIR (default /var/cache/tessera/tools).

    kubernetes_test.py --source CHECKOUT --work DIR
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import unittest
from pathlib import Path

import yaml

import topology

SOURCE = Path(".")
WORK = Path(".")
TOOLS = Path(os.environ.get("TESSERA_TOOLS_DIR", "/var/cache/tessera/tools"))
KUSTOMIZE = TOOLS / "bin/kustomize"
KUBECONFORM = TOOLS / "bin/kubeconform"
# The release the schemas are of: a current one that clusters run.
KUBERNETES_VERSION = "1.33.0"
SCHEMAS = TOOLS / "kubernetes-json-schema"
SCHEMA_LOCATION = (f"{SCHEMAS}/{{{{ .NormalizedKubernetesVersion }}}}-local{{{{ .StrictSuffix }}}}"
                   "/{{ .ResourceKind }}{{ .KindSuffix }}.json")


def kustomize(folder):
    """The rendered YAML of a kustomization, or the error."""
    result = subprocess.run([str(KUSTOMIZE), "build", str(folder)], capture_output=True,
                            text=True)
    return result.returncode, result.stdout, result.stderr


def kubeconform(text):
    """kubeconform's exit code and its report on YAML `text`."""
    result = subprocess.run([str(KUBECONFORM), "-strict", "-summary", "-kubernetes-version",
                             KUBERNETES_VERSION, "-schema-location", SCHEMA_LOCATION, "-"],
                            input=text, capture_output=True, text=True)
    return result.returncode, result.stdout + result.stderr


def resources(text):
    return {(r["kind"], r["metadata"]["name"]): r for r in yaml.safe_load_all(text) if r}


def container(resource):
    (only,) = resource["spec"]["template"]["spec"]["containers"]
    return only


class Tools(unittest.TestCase):
    def test_the_tools_are_installed(self):
        for tool in (KUSTOMIZE, KUBECONFORM, SCHEMAS / f"v{KUBERNETES_VERSION}-local-strict"):
            self.assertTrue(tool.exists(),
                            f"{tool} is missing: deploy/install-deps.sh installs it")


class Rendered(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.text = {}
        for name in ("base", "overlays/gpu"):
            rc, out, err = kustomize(SOURCE / "deploy/kubernetes" / name)
            if rc != 0:
                raise AssertionError(f"kustomize build {name} exited {rc}: {err}")
            cls.text[name] = out
        cls.base = resources(cls.text["base"])
        cls.gpu = resources(cls.text["overlays/gpu"])

    def test_every_resource_is_valid_in_strict_mode(self):
        for name, text in self.text.items():
            rc, report = kubeconform(text)
            self.assertEqual(rc, 0, f"{name}: {report}")
            self.assertIn("Valid: 5, Invalid: 0, Errors: 0, Skipped: 0", report, name)

    def test_base_has_the_server_its_volume_and_service_and_the_workers(self):
        self.assertEqual(sorted(self.base), [
            ("Deployment", "tessera-server"),
            ("PersistentVolumeClaim", "tessera-server-data"),
            ("Service", "tessera-server"),
            ("Service", "tessera-worker"),
            ("StatefulSet", "tessera-worker"),
        ])
        self.assertEqual(sorted(self.gpu), sorted(self.base))

    def test_server_runs_the_topology_s_server_with_its_state_on_the_claim(self):
        server = self.base[("Deployment", "tessera-server")]
        self.assertEqual(server["spec"]["replicas"], 1)
        self.assertEqual(server["spec"]["strategy"]["type"], "Recreate")
        main = container(server)
        self.assertEqual(main["image"], "tessera-server:0.1.0")
        self.assertEqual(main["args"],
                         topology.server_args("0.0.0.0", "$(POD_IP)") + topology.DATA_ARGS)
        env = {e["name"]: e["valueFrom"] for e in main["env"]}
        self.assertEqual(env["POD_IP"], {"fieldRef": {"fieldPath": "status.podIP"}})
        self.assertEqual(env["TESSERA_ADMIN_TOKEN"],
                         {"secretKeyRef": {"name": "tessera-admin", "key": "token"}})
        self.assertEqual(env["TESSERA_JOIN_TOKEN"],
                         {"secretKeyRef": {"name": "tessera-join", "key": "token"}})
        mounts = {m["mountPath"]: m for m in main["volumeMounts"]}
        volumes = {v["name"]: v for v in server["spec"]["template"]["spec"]["volumes"]}
        self.assertEqual(sorted(mounts), sorted([topology.DATA_DIR, topology.DATA_SETS]))
        state = volumes[mounts[topology.DATA_DIR]["name"]]
        self.assertEqual(state["persistentVolumeClaim"]["claimName"], "tessera-server-data")
        self.assert_reads_the_data_sets(server, main)
        self.assertEqual(main["readinessProbe"]["httpGet"]["path"], "/healthz")

    def assert_reads_the_data_sets(self, workload, main):
        """The data sets' host folder, read-only, where the scenes look."""
        mounts = {m["mountPath"]: m for m in main["volumeMounts"]}
        volumes = {v["name"]: v for v in workload["spec"]["template"]["spec"]["volumes"]}
        mount = mounts[topology.DATA_SETS]
        self.assertTrue(mount["readOnly"])
        self.assertEqual(volumes[mount["name"]]["hostPath"],
                         {"path": topology.DATA_SETS, "type": "Directory"})

    def test_workers_read_the_data_sets(self):
        workers = self.base[("StatefulSet", "tessera-worker")]
        self.assert_reads_the_data_sets(workers, container(workers))

    def test_service_publishes_the_topology_s_ports(self):
        service = self.base[("Service", "tessera-server")]
        ports = {"workers": topology.WORKERS_PORT, "http": topology.HTTP_PORT,
                 "grpc": topology.GRPC_PORT}
        self.assertEqual({p["name"]: p["port"] for p in service["spec"]["ports"]}, ports)
        server = container(self.base[("Deployment", "tessera-server")])
        self.assertEqual({p["name"]: p["containerPort"] for p in server["ports"]}, ports)
        self.assertEqual(service["spec"]["selector"],
                         self.base[("Deployment", "tessera-server")]["spec"]["selector"]
                         ["matchLabels"])

    def test_workers_join_the_service_as_the_topology_s_workers(self):
        workers = self.base[("StatefulSet", "tessera-worker")]
        self.assertEqual(workers["spec"]["serviceName"], "tessera-worker")
        self.assertEqual(self.base[("Service", "tessera-worker")]["spec"]["clusterIP"], "None")
        worker = container(workers)
        self.assertEqual(worker["image"], "tessera-worker:0.1.0")
        self.assertEqual(worker["args"],
                         topology.worker_args("tessera-server", "$(POD_NAME)", "$(POD_IP)"))
        self.assertNotIn("limits", worker["resources"], "the base asks for no GPU")
        env = {e["name"]: e["valueFrom"] for e in worker["env"]}
        self.assertEqual(env["TESSERA_JOIN_TOKEN"],
                         {"secretKeyRef": {"name": "tessera-join", "key": "token"}})

    def test_gpu_overlay_asks_for_a_gpu_and_renders_with_egl(self):
        worker = container(self.gpu[("StatefulSet", "tessera-worker")])
        self.assertEqual(worker["resources"]["limits"], {"nvidia.com/gpu": 1})
        self.assertEqual(worker["args"], topology.worker_args(
            "tessera-server", "$(POD_NAME)", "$(POD_IP)", backend=topology.GPU_WORKER_BACKEND))
        env = {e["name"]: e.get("value") for e in worker["env"]}
        self.assertIn("graphics", env["NVIDIA_DRIVER_CAPABILITIES"])
        self.assertEqual(self.gpu[("Deployment", "tessera-server")],
                         self.base[("Deployment", "tessera-server")], "the server stays")


class Refused(unittest.TestCase):
    """Copies of deploy/kubernetes/ with one fault each."""

    def copy_with(self, name, file, edit):
        tree = WORK / name
        shutil.rmtree(tree, ignore_errors=True)
        shutil.copytree(SOURCE / "deploy/kubernetes", tree)
        path = tree / file
        text = path.read_text()
        changed = edit(text)
        self.assertNotEqual(changed, text, f"{name}: the edit found nothing to change")
        path.write_text(changed)
        return tree

    def assert_invalid(self, tree, complaint):
        rc, out, err = kustomize(tree / "base")
        self.assertEqual(rc, 0, err)
        rc, report = kubeconform(out)
        self.assertNotEqual(rc, 0, f"kubeconform accepted it: {report}")
        self.assertIn("Invalid: 1", report)
        self.assertRegex(report, complaint)

    def test_a_misspelt_field_is_refused(self):
        tree = self.copy_with("misspelt", "base/worker-statefulset.yaml",
                              lambda t: t.replace("  replicas: 3\n", "  replicaz: 3\n"))
        self.assert_invalid(tree, r"StatefulSet tessera-worker is invalid: .*'replicaz' not allowed")

    def test_a_value_of_the_wrong_type_is_refused(self):
        # containerPort's schema is in _definitions.json: the rewritten
        # references are followed.
        tree = self.copy_with("wrong-type", "base/server-deployment.yaml",
                              lambda t: t.replace("containerPort: 8080", "containerPort: http"))
        self.assert_invalid(tree, r"Deployment tessera-server is invalid: .*containerPort")

    def test_gpu_overlay_refuses_a_base_whose_arguments_moved(self):
        def move(text):
            # --backend first instead of last.
            return re.sub(r" +- --backend\n +- osmesa\n", "", text).replace(
                "            - join\n", "            - join\n            - --backend\n"
                "            - osmesa\n")
        tree = self.copy_with("moved-arguments", "base/worker-statefulset.yaml", move)
        rc, _, err = kustomize(tree / "overlays/gpu")
        self.assertNotEqual(rc, 0, "the overlay would replace another argument")
        self.assertIn("test", err.lower())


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

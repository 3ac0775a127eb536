"""clients/python as its users get it: installed with pip from a copy of the
checkout into a fresh virtual environment (offline: Debian's grpcio, protobuf,
NumPy and Pillow seen through --system-site-packages; its API modules
generated as it is built), then used against a fresh tessera-server with one
synthetic local worker: a program that goes through the package's calls and
checks what each gives, and docs/python_client.ipynb executed by nbclient.
Skipped (exit 77) where a package it needs is missing;
deploy/install-deps.sh installs them.

    python_client_test.py --bin-dir DIR --source-dir DIR --work DIR
"""
import json
import os
import shutil
import subprocess
import sys

from tessera_server import TOKEN, TesseraServer, missing, one_synthetic_worker, test_arguments

SKIPPED = 77
# Installing builds the API's modules; a loaded machine may take a while.
INSTALL_SECONDS = 300
RUN_SECONDS = 120
KERNEL = "tessera-client-test"

# What the program checks, run by the environment's Python: each step's
# answer, as a user of the package would rely on it.
PROGRAM = r'''
import os, sys
import numpy as np
from tessera_client import Client, TesseraError

client = Client("grpc://" + os.environ["TESSERA_GRPC"], api_key=os.environ["TESSERA_KEY"])
failures = []
def check(condition, what):
    if not condition:
        failures.append(what)

check([n.name for n in client.nodes()] == ["local-0"], "nodes")
session = client.create_session(config="1-window", scene="sphere", width=96, height=64)
image = session.frame(timeout=20)
check(image.shape == (64, 96, 3) and image.dtype == np.uint8, f"frame: {image.shape} {image.dtype}")
# The sphere on its background: not one flat color.
check(len(np.unique(image.reshape(-1, 3), axis=0)) > 1, "frame: one color only")
shown = session.camera.orbit(azimuth=40)
moved = session.frame_message(after=shown - 1, timeout=20)
check(moved.number >= shown and moved.image.shape == (64, 96, 3),
      f"orbit: frame {moved.number}, the move's {shown}")
check(not np.array_equal(moved.image, image), "orbit: the picture did not change")
# On demand: the watch gets the newest frame at once, then waits for the
# next; leaving the loop cancels it.
check(session.render(1).state in ("starting", "running"), "render")
frames = []
for frame in session.watch_frames(format="png"):
    frames.append(frame)
    break
check(len(frames) == 1 and frames[0].image.shape == (64, 96, 3) and frames[0].number >= moved.number,
      f"watch_frames: {[f.number for f in frames]}")
# Frames were reported by now: the watched one carries the newest report.
check(frames and frames[0].report is not None and 0 < frames[0].report.frame <= frames[0].number,
      f"watch_frames: report {frames[0].report if frames else None}")
check(session.stats().frames_done >= 1, "stats")
check(session.id in [s.id for s in client.sessions()], "sessions")
check(session.delete().state == "closed", "delete")
try:
    client.session("s99")
    failures.append("session s99 found")
except TesseraError as error:
    check(error.code == "not_found" and error.field == "id", f"s99: {error}")
try:
    Client(os.environ["TESSERA_GRPC"], api_key="wrong").nodes()
    failures.append("a wrong key was taken")
except TesseraError as error:
    check(error.code == "unauthenticated", f"wrong key: {error}")
for failure in failures:
    print("FAILED:", failure)
sys.exit(1 if failures else 0)
'''

# Executes a notebook (argv: in, out, kernel). Debian 12's ipywidgets 6 opens
# its widgets in the protocol before `state`, which nbclient 0.7 reads to
# keep a widget's state in the executed notebook: such a widget runs as
# anywhere, its state is left out.
NOTEBOOK_RUNNER = r"""
import sys
import nbclient, nbformat

class Runner(nbclient.NotebookClient):
    def on_comm_open_jupyter_widget(self, msg):
        if "state" not in msg["content"].get("data", {}):
            return None
        return super().on_comm_open_jupyter_widget(msg)

notebook = nbformat.read(sys.argv[1], as_version=4)
Runner(notebook, timeout=60, kernel_name=sys.argv[3]).execute()
nbformat.write(notebook, sys.argv[2])
"""


def main():
    args = test_arguments(__doc__).parse_args()
    lacking = missing(("grpc", "google.protobuf", "numpy", "PIL", "setuptools", "pip",
                       "nbclient", "nbformat", "ipykernel", "ipywidgets"),
                      ("protoc", "grpc_python_plugin"))
    if lacking:
        print(f"python_client_test: skipped: no {', '.join(lacking)} for {sys.executable} "
              "(deploy/install-deps.sh installs them)")
        return SKIPPED
    source = os.path.abspath(args.source_dir)
    work = os.path.abspath(args.work)
    shutil.rmtree(work, ignore_errors=True)
    # The package and the API it is built from, copied: pip builds in the
    # tree it is given, and the checkout stays as it is.
    tree = os.path.join(work, "checkout")
    shutil.copytree(os.path.join(source, "clients", "python"),
                    os.path.join(tree, "clients", "python"))
    shutil.copytree(os.path.join(source, "api"), os.path.join(tree, "api"))
    venv = os.path.join(work, "venv")
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", venv], check=True)
    python = os.path.join(venv, "bin", "python")
    subprocess.run([python, "-m", "pip", "install", "--quiet", "--no-index", "--no-deps",
                    "--no-build-isolation", os.path.join(tree, "clients", "python")],
                   check=True, timeout=INSTALL_SECONDS)
    # The notebook's kernel is the environment's Python, by a name of its own.
    subprocess.run([python, "-m", "ipykernel", "install", "--prefix", venv, "--name", KERNEL],
                   check=True, capture_output=True)
    installed = subprocess.run(
        [python, "-c", "import tessera_client, tessera.v1.service_pb2_grpc as g; "
                       "print(tessera_client.__file__)"],
        capture_output=True, text=True, check=True).stdout.strip()
    if not installed.startswith(venv):
        print(f"python_client_test: FAILED: tessera_client imported from {installed}, "
              f"not the environment {venv}")
        return 1

    failures = []
    with TesseraServer(one_synthetic_worker(args.bin_dir), os.path.join(work, "server")) as server:
        server.wait_for_alive_nodes(1)
        env = dict(os.environ, TESSERA_GRPC=server.grpc, TESSERA_KEY=TOKEN)
        program = subprocess.run([python, "-c", PROGRAM], env=env, capture_output=True,
                                 text=True, timeout=RUN_SECONDS)
        if program.returncode != 0:
            failures.append(f"the program: exit {program.returncode}\n{program.stdout}"
                            f"{program.stderr}")
        notebook = os.path.join(source, "docs", "python_client.ipynb")
        executed = os.path.join(work, "python_client.ipynb")
        run = subprocess.run(
            [python, "-c", NOTEBOOK_RUNNER, notebook, executed, KERNEL],
            env=env, capture_output=True, text=True, timeout=RUN_SECONDS)
        if run.returncode != 0:
            failures.append(f"the notebook: exit {run.returncode}\n{run.stderr[-3000:]}")
        else:
            with open(executed) as f:
                outputs = [json.dumps(cell.get("outputs", [])) for cell in json.load(f)["cells"]
                           if cell["cell_type"] == "code"]
            # The cells whose answers say the session worked.
            for want in ("local-0", "(240, 320, 3), dtype('uint8')", "(True, 5)",
                         "(240, 320, 3)", "closed"):
                if not any(want in output for output in outputs):
                    failures.append(f"the notebook: no output {want!r}")
    for failure in failures:
        print("python_client_test: FAILED:", failure)
    if failures:
        return 1
    print("python_client_test: tessera-client installed with pip, its program and the "
          "notebook ran against the server")
    return 0


if __name__ == "__main__":
    sys.exit(main())

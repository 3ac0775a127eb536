"""Bad input against the HTTP API: schemathesis generates requests from
api/openapi.yaml (valid and invalid ones, seeded) and sends them to a real
tessera-server with a synthetic local agent; no answer may be a 5xx, every
answer the spec describes must match its schema, and afterwards the server
and its agent still answer.

    schemathesis_test.py --bin-dir DIR --source-dir DIR --schemathesis EXE --work DIR
"""

import argparse
import json
import os
import shutil
import subprocess
import sys

from tessera_server import TOKEN, TesseraServer

# Bounds the generated run well inside ctest's 120 s for the test; the run
# itself stops generating after schemathesis.toml's max-time.
RUN_SECONDS = 70
SESSION = {"config": "1-window", "scene": "sphere", "width": 64, "height": 48}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bin-dir", required=True)
    parser.add_argument("--source-dir", required=True)
    parser.add_argument("--schemathesis", required=True)
    parser.add_argument("--work", required=True)
    args = parser.parse_args()
    if not os.access(args.schemathesis, os.X_OK):
        sys.exit(f"{args.schemathesis}: not an executable; deploy/install-deps.sh installs it")

    # The reports of this run only: its requests and answers, for a failure.
    report = os.path.join(args.work, "report")
    shutil.rmtree(report, ignore_errors=True)
    here = os.path.dirname(os.path.abspath(__file__))
    argv = [os.path.join(args.bin_dir, "tessera-server"), "--workers", "tcp://127.0.0.1:0",
            "--listen", "127.0.0.1:0", "--local-workers", "1", "--local-backend", "synthetic",
            "--admin-token", TOKEN]
    with TesseraServer(argv, args.work) as server:
        server.wait_for_alive_nodes(1)
        # The spec's example id, so that requests reach a session, not only 404s.
        status, body = server.request("POST", "/v1/sessions", SESSION)
        if status != 201 or json.loads(body)["id"] != "s1":
            sys.exit(f"POST /v1/sessions: {status} {body!r}, expected 201 with id s1")
        command = [args.schemathesis, "--config-file", os.path.join(here, "schemathesis.toml"),
                   "run", os.path.abspath(os.path.join(args.source_dir, "api", "openapi.yaml")),
                   "--url", server.url, "--header", f"Authorization: Bearer {TOKEN}",
                   "--report", "junit,ndjson", "--report-dir", report]
        print(" ".join(command), flush=True)
        try:
            run = subprocess.run(command, cwd=args.work, timeout=RUN_SECONDS)
        except subprocess.TimeoutExpired:
            sys.exit(f"schemathesis still running after {RUN_SECONDS} s: a request hangs?\n"
                     + server.log())
        if not server.alive():
            sys.exit(f"the server exited ({server.process.returncode}) under schemathesis\n"
                     + server.log())
        status, body = server.request("GET", "/healthz", timeout=5)
        if status != 200:
            sys.exit(f"/healthz after schemathesis: {status} {body!r}\n" + server.log())
        # The agent survived too: what the requests reached behind the server.
        server.wait_for_alive_nodes(1)
        if run.returncode != 0:
            sys.exit(f"schemathesis failed ({run.returncode}); the server's log:\n" + server.log())
    print("schemathesis: no failure; the server and its agent still answer")


if __name__ == "__main__":
    main()

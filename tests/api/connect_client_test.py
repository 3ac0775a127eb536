"""The Connect protocol as a client no one here wrote speaks it: `buf curl`
(buf's Connect client, connect-go underneath), which sends binary protobuf
(`Content-Type: application/proto`) by default, with its timeout and
accepting gzip, against a fresh tessera-server with one synthetic local
worker. Each call's answer is checked, and so are the headers both ways. Skipped (exit 77) where
buf is not installed; deploy/install-deps.sh installs it where Go is.

    connect_client_test.py --bin-dir DIR --source-dir DIR --work DIR [--buf PATH]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

from tessera_server import TOKEN, TesseraServer

SKIPPED = 77
# A call answers in well under a second; a loaded machine may take longer.
CALL_SECONDS = 30


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bin-dir", required=True)
    parser.add_argument("--source-dir", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--buf", default=shutil.which("buf") or "/var/cache/tessera/tools/bin/buf")
    args = parser.parse_args()
    if not os.access(args.buf, os.X_OK):
        print(f"connect_client_test: skipped: no buf at {args.buf} (deploy/install-deps.sh "
              "installs it where Go is)")
        return SKIPPED
    schema = os.path.join(os.path.abspath(args.source_dir), "api")

    def buf_curl(server, method, data, key=TOKEN, verbose=False):
        # --timeout: sent as Connect-Timeout-Ms.
        command = [args.buf, "curl", "--schema", schema, "--data", json.dumps(data),
                   "--timeout", "20s"]
        if key:
            command += ["--header", f"Authorization: Bearer {key}"]
        if verbose:
            command.append("-v")
        command.append(f"{server.url}/tessera.v1.{method}")
        done = subprocess.run(command, capture_output=True, text=True, timeout=CALL_SECONDS)
        return done.returncode, done.stdout, done.stderr

    failures = []

    def check(condition, what):
        if not condition:
            failures.append(what)

    argv = [os.path.join(args.bin_dir, "tessera-server"), "--workers", "tcp://127.0.0.1:0",
            "--listen", "127.0.0.1:0", "--local-workers", "1", "--local-backend", "synthetic",
            "--admin-token", TOKEN]
    with TesseraServer(argv, args.work) as server:
        server.wait_for_alive_nodes(1)

        code, out, err = buf_curl(server, "Nodes/ListNodes", {}, verbose=True)
        check(code == 0, f"ListNodes: exit {code}: {err}")
        if code == 0:
            nodes = json.loads(out)["nodes"]
            check([n["name"] for n in nodes] == ["local-0"], f"ListNodes: {out}")
        # buf's default codec both ways: binary protobuf.
        check("> (#1) Content-Type: application/proto" in err, f"request codec: {err}")
        check("< (#1) Content-Type: application/proto" in err, f"answer codec: {err}")

        # The config as text, with a comment that makes the answer, which
        # carries it, larger than a KiB.
        with open(os.path.join(args.source_dir, "configs", "1-window.eqc")) as eqc:
            config_text = eqc.read() + "# " + "padding " * 128 + "\n"
        code, out, err = buf_curl(server, "Sessions/CreateSession",
                                  {"config_text": config_text, "scene": "sphere", "width": 64,
                                   "height": 48}, verbose=True)
        check(code == 0, f"CreateSession: exit {code}: {err}")
        check("> (#1) Connect-Timeout-Ms: " in err, f"no timeout sent: {err}")
        # Over a KiB: gzip, as buf accepts it.
        check("< (#1) Content-Encoding: gzip" in err, f"answer not compressed: {err}")
        if code == 0:
            made = json.loads(out)
            check(made.get("id") == "s1" and made.get("configText") == config_text,
                  f"CreateSession: {out}")
            code, out, err = buf_curl(server, "Sessions/GetSession", {"id": "s1"})
            check(code == 0 and json.loads(out).get("id") == "s1", f"GetSession: {code} {out}")

        # Errors: the Connect error body, its code the client's.
        code, out, err = buf_curl(server, "Sessions/GetSession", {"id": "s9"})
        check(code != 0, "GetSession of no session succeeded")
        # buf prints the error body on stderr.
        check('"code": "not_found"' in err and "no session 's9'" in err,
              f"GetSession s9: {out} {err}")
        code, out, err = buf_curl(server, "Nodes/ListNodes", {}, key="")
        check(code != 0 and '"code": "unauthenticated"' in err,
              f"ListNodes without a key: {code} {out} {err}")
    if failures:
        for failure in failures:
            print("connect_client_test: FAILED:", failure)
        return 1
    print("connect_client_test: buf curl spoke the Connect protocol in binary protobuf")
    return 0


if __name__ == "__main__":
    sys.exit(main())

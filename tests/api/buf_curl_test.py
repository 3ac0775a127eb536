"""The API as a client no one here wrote speaks it: `buf curl` (buf's client,
connect-go underneath), against a fresh tessera-server with one synthetic
local worker. In the Connect protocol, which it sends in binary protobuf
(`Content-Type: application/proto`) by default, with its timeout and
accepting gzip, given the schema, a server stream too; in gRPC-Web on the
HTTP port; and in gRPC over HTTP/2 at the server's
`grpc:` address, given no schema: buf learns it from server reflection. Each
call's answer is checked, and for Connect the headers both ways. Skipped
(exit 77) where buf is not installed; deploy/install-deps.sh installs it
where Go is.

    buf_curl_test.py --bin-dir DIR --source-dir DIR --work DIR [--buf PATH]
"""
import json
import os
import subprocess
import sys

from tessera_server import (TOKEN, Checks, TesseraServer, buf_argument, buf_missing,
                            one_synthetic_worker, test_arguments)

SKIPPED = 77
# A call answers in well under a second; a loaded machine may take longer.
CALL_SECONDS = 30


def main():
    parser = test_arguments(__doc__)
    buf_argument(parser)
    args = parser.parse_args()
    if skipped := buf_missing("buf_curl_test", args.buf):
        print(skipped)
        return SKIPPED
    schema = os.path.join(os.path.abspath(args.source_dir), "api")

    def buf_curl(server, method, data, key=TOKEN, verbose=False, extra=()):
        # --timeout: sent as Connect-Timeout-Ms.
        command = [args.buf, "curl", "--schema", schema, "--data", json.dumps(data),
                   "--timeout", "20s", *extra]
        if key:
            command += ["--header", f"Authorization: Bearer {key}"]
        if verbose:
            command.append("-v")
        command.append(f"{server.url}/tessera.v1.{method}")
        done = subprocess.run(command, capture_output=True, text=True, timeout=CALL_SECONDS)
        return done.returncode, done.stdout, done.stderr

    def buf_grpc(server, method, data=None, key=TOKEN):
        # No --schema: buf asks the server's reflection service.
        command = [args.buf, "curl", "--protocol", "grpc", "--http2-prior-knowledge",
                   "--timeout", "20s"]
        if data is not None:
            command += ["--data", json.dumps(data)]
        if key:
            command += ["--header", f"Authorization: Bearer {key}"]
        command.append(f"http://{server.grpc}{method}")
        done = subprocess.run(command, capture_output=True, text=True, timeout=CALL_SECONDS)
        return done.returncode, done.stdout, done.stderr

    check = Checks("buf_curl_test")
    with TesseraServer(one_synthetic_worker(args.bin_dir), args.work) as server:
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

        # A server stream in the Connect protocol: envelopes over HTTP/1.1,
        # then the end of the stream, which carries its error.
        code, out, err = buf_curl(server, "Sessions/WatchFrames", {"id": "s1", "max_frames": 1})
        check(code == 0 and out.count('"contentType": "image/png"') == 1,
              f"Connect WatchFrames: exit {code}: {out[:300]} {err}")
        code, out, err = buf_curl(server, "Sessions/WatchSession", {"id": "s9"})
        check(code != 0 and '"code": "not_found"' in err and "no session 's9'" in err,
              f"Connect WatchSession s9: {code} {out} {err}")
        code, out, err = buf_curl(server, "Sessions/WatchFrames", {"id": "s1"}, key="")
        check(code != 0 and '"code": "unauthenticated"' in err and "Bearer" in err,
              f"Connect WatchFrames without a key: {code} {out} {err}")

        # gRPC-Web on the HTTP port: unary, a stream, an error.
        web = ["--protocol", "grpcweb"]
        code, out, err = buf_curl(server, "Nodes/ListNodes", {}, extra=web)
        check(code == 0 and [n["name"] for n in json.loads(out or "{}").get("nodes", [])]
              == ["local-0"], f"gRPC-Web ListNodes: exit {code}: {out} {err}")
        code, out, err = buf_curl(server, "Sessions/WatchFrames", {"id": "s1", "max_frames": 1},
                                  extra=web)
        check(code == 0 and out.count('"contentType": "image/png"') == 1,
              f"gRPC-Web WatchFrames: exit {code}: {out[:300]} {err}")
        code, out, err = buf_curl(server, "Sessions/GetSession", {"id": "s9"}, extra=web)
        check(code != 0 and '"code": "not_found"' in err and "no session 's9'" in err,
              f"gRPC-Web GetSession s9: {code} {out} {err}")

        # gRPC, the schema from reflection.
        listed = subprocess.run(
            [args.buf, "curl", "--protocol", "grpc", "--http2-prior-knowledge",
             "--list-services", f"http://{server.grpc}"],
            capture_output=True, text=True, timeout=CALL_SECONDS)
        services = set(listed.stdout.split())
        check(listed.returncode == 0 and {
            "tessera.v1.Applications", "tessera.v1.Nodes", "tessera.v1.Reservations",
            "tessera.v1.Samples", "tessera.v1.Sessions", "grpc.health.v1.Health",
            "grpc.reflection.v1alpha.ServerReflection"} <= services,
            f"gRPC --list-services: exit {listed.returncode}: {listed.stdout} {listed.stderr}")
        code, out, err = buf_grpc(server, "/grpc.health.v1.Health/Check", {}, key="")
        check(code == 0 and json.loads(out or "{}").get("status") == "SERVING",
              f"gRPC health: exit {code}: {out} {err}")
        code, out, err = buf_grpc(server, "/tessera.v1.Nodes/ListNodes", {})
        check(code == 0 and [n["name"] for n in json.loads(out or "{}").get("nodes", [])]
              == ["local-0"], f"gRPC ListNodes: exit {code}: {out} {err}")
        code, out, err = buf_grpc(server, "/tessera.v1.Sessions/GetSession", {"id": "s1"})
        check(code == 0 and json.loads(out or "{}").get("id") == "s1",
              f"gRPC GetSession: exit {code}: {out} {err}")
        # A server stream, ended by its max_frames.
        code, out, err = buf_grpc(server, "/tessera.v1.Sessions/WatchFrames",
                                  {"id": "s1", "max_frames": 1})
        check(code == 0 and out.count('"contentType": "image/png"') == 1,
              f"gRPC WatchFrames: exit {code}: {out[:300]} {err}")
        code, out, err = buf_grpc(server, "/tessera.v1.Sessions/GetSession", {"id": "s9"})
        check(code != 0 and '"code": "not_found"' in err and "no session 's9'" in err,
              f"gRPC GetSession s9: {code} {out} {err}")
        code, out, err = buf_grpc(server, "/tessera.v1.Nodes/ListNodes", {}, key="")
        check(code != 0 and '"code": "unauthenticated"' in err,
              f"gRPC ListNodes without a key: {code} {out} {err}")
    return check.report("buf curl spoke the Connect protocol in binary protobuf, gRPC-Web, "
                        "and gRPC with the schema from reflection")


if __name__ == "__main__":
    sys.exit(main())

"""The API as connect-python (the Connect project's own Python client, its
stubs generated from api/ here by protoc-gen-connect-python, never copied)
speaks it, in each of its three protocols: the Connect protocol in binary
protobuf and in JSON and gRPC-Web on the HTTP port, gRPC over HTTP/2 on the
port of the server's `grpc:` line. With its defaults, every request is gzip
(unary bodies, a stream's envelope or frame). Against a fresh tessera-server
with one synthetic local worker, in each protocol: create a session, take
its frame, watch 10 frames of it, move its camera, take the frame that shows
it, delete it; list sessions with a GET (Connect's, for a method without side
effects); an unknown session and a missing key as their codes. Skipped (exit
77) where the environment deploy/install-deps.sh makes with those packages
is missing.

    connect_client_test.py --bin-dir DIR --source-dir DIR --work DIR
"""
import glob
import os
import subprocess
import sys

from tessera_server import TOKEN, Checks, TesseraServer, missing, one_synthetic_worker, test_arguments

SKIPPED = 77
# Timeouts of calls, in ms: a call answers in well under a second, a first
# frame within seconds; a loaded machine may take longer.
CALL_MS = 30000
JPEG_SIGNATURE = b"\xff\xd8"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
WATCHED = 10


def generate_stubs(source_dir, out):
    """The API's messages (protoc's Python) and Connect clients
    (protoc-gen-connect-python, beside this Python) generated into `out`."""
    api = os.path.join(source_dir, "api")
    os.makedirs(out, exist_ok=True)
    plugin = os.path.join(os.path.dirname(sys.executable), "protoc-gen-connect-python")
    subprocess.run([sys.executable, "-m", "grpc_tools.protoc", f"-I{api}",
                    f"--python_out={out}", f"--plugin=protoc-gen-connect-python={plugin}",
                    f"--connect-python_out={out}",
                    *sorted(glob.glob(os.path.join(api, "tessera", "v1", "*.proto")))],
                   check=True)
    sys.path.insert(0, out)


def one_protocol(check, name, api, clients, key):
    """The round of calls in one protocol: `clients` makes (service's client
    class) -> client; `key` the application's headers."""
    from connectrpc.code import Code
    from connectrpc.errors import ConnectError
    from tessera.v1 import service_connect

    sessions = clients(service_connect.SessionsClientSync)
    made = sessions.create_session(
        api.CreateSessionRequest(config="1-window", scene="sphere", width=64, height=48,
                                 continuous=True), headers=key, timeout_ms=CALL_MS)
    check(made.id and made.state in ("queued", "starting", "running"),
          f"{name}: CreateSession: {made}")
    first = sessions.get_frame(api.GetFrameRequest(id=made.id, timeout_ms=20000), headers=key,
                               timeout_ms=CALL_MS)
    check(first.image.startswith(PNG_SIGNATURE) and (first.width, first.height) == (64, 48),
          f"{name}: GetFrame: {first.content_type} {first.width}x{first.height}")

    frames = list(sessions.watch_frames(
        api.WatchFramesRequest(id=made.id, format="jpeg", max_frames=WATCHED), headers=key,
        timeout_ms=CALL_MS))
    numbers = [f.frame for f in frames]
    check(len(frames) == WATCHED and numbers == sorted(set(numbers))
          and all(f.image.startswith(JPEG_SIGNATURE) for f in frames),
          f"{name}: WatchFrames: frames {numbers}, expected {WATCHED} JPEG, each newer")
    # A continuous session has reported frames by its tenth watched one.
    check(frames and frames[-1].HasField("report") and frames[-1].report.frame > 0
          and frames[-1].report.frame <= frames[-1].frame
          and "draw" in frames[-1].report.stages,
          f"{name}: WatchFrames: the last frame's report: {frames[-1].report if frames else None}")

    moved = sessions.set_camera(api.SetCameraRequest(id=made.id, azimuth=30), headers=key,
                                timeout_ms=CALL_MS)
    shown = sessions.get_frame(
        api.GetFrameRequest(id=made.id, after=moved.frame - 1, timeout_ms=20000), headers=key,
        timeout_ms=CALL_MS)
    check(shown.frame >= moved.frame, f"{name}: frame {shown.frame} after camera's {moved.frame}")

    listed = sessions.list_sessions(api.ListSessionsRequest(), headers=key, timeout_ms=CALL_MS,
                                    use_get=True)
    check(made.id in [s.id for s in listed.sessions], f"{name}: ListSessions (GET): {listed}")

    deleted = sessions.delete_session(api.DeleteSessionRequest(id=made.id), headers=key,
                                      timeout_ms=CALL_MS)
    check(deleted.state == "closed", f"{name}: DeleteSession: {deleted.state}")

    for what, call, code in (
            ("GetSession s99", lambda: sessions.get_session(
                api.GetSessionRequest(id="s99"), headers=key, timeout_ms=CALL_MS),
             Code.NOT_FOUND),
            ("WatchFrames s99", lambda: list(sessions.watch_frames(
                api.WatchFramesRequest(id="s99"), headers=key, timeout_ms=CALL_MS)),
             Code.NOT_FOUND),
            ("ListSessions without a key", lambda: sessions.list_sessions(
                api.ListSessionsRequest(), timeout_ms=CALL_MS), Code.UNAUTHENTICATED)):
        try:
            call()
            check.fail(f"{name}: {what} succeeded")
        except ConnectError as error:
            check(error.code == code, f"{name}: {what}: {error.code} {error.message}")


def main():
    args = test_arguments(__doc__).parse_args()
    lacking = missing(("connectrpc", "pyqwest", "grpc_tools", "google.protobuf"))
    if lacking or not os.access(
            os.path.join(os.path.dirname(sys.executable), "protoc-gen-connect-python"), os.X_OK):
        print(f"connect_client_test: skipped: {sys.executable} lacks "
              f"{', '.join(lacking) or 'protoc-gen-connect-python'} (deploy/install-deps.sh "
              "makes /opt/tessera-connect with connect-python and its generator)")
        return SKIPPED
    generate_stubs(os.path.abspath(args.source_dir), os.path.join(args.work, "stubs"))
    import pyqwest
    from connectrpc.protocol import ProtocolType
    from tessera.v1 import service_connect
    from tessera.v1 import service_pb2 as api

    check = Checks("connect_client_test")
    with TesseraServer(one_synthetic_worker(args.bin_dir), args.work) as server:
        server.wait_for_alive_nodes(1)
        admin = {"authorization": f"Bearer {TOKEN}"}
        application = service_connect.ApplicationsClientSync(server.url).create_application(
            api.CreateApplicationRequest(name="connect"), headers=admin, timeout_ms=CALL_MS)
        key = {"authorization": f"Bearer {application.api_key}"}
        # gRPC needs HTTP/2; the server's gRPC port speaks it without TLS,
        # so by prior knowledge.
        http2 = pyqwest.SyncClient(pyqwest.SyncHTTPTransport(
            http_version=pyqwest.HTTPVersion.HTTP2))
        protocols = (
            ("Connect, binary", lambda c: c(server.url)),
            ("Connect, JSON", lambda c: c(server.url, proto_json=True)),
            ("gRPC-Web", lambda c: c(server.url, protocol=ProtocolType.GRPC_WEB)),
            ("gRPC", lambda c: c(f"http://{server.grpc}", protocol=ProtocolType.GRPC,
                                 http_client=http2)))
        for name, clients in protocols:
            one_protocol(check, name, api, clients, key)
    return check.report("connect-python made, watched, moved and deleted a session in the "
                        "Connect protocol (binary and JSON), gRPC-Web and gRPC")


if __name__ == "__main__":
    sys.exit(main())

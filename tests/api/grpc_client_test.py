"""The API over gRPC as a Python program speaks it: grpcio with stubs generated
from api/ here (protoc and grpc_python_plugin, never copied), against a fresh
tessera-server with one synthetic local worker, at the address of its `grpc:`
line. The program checks health, makes an application, and with that
application's key creates a session, takes its frame, moves the camera, takes
the frame that shows it, and deletes the session; watches a continuous
session's frames at a rate and a count (each with the newest frame report),
cancels a watch, watches a session's changes until it ends and a
load-equalized session's splits; then errors: an unknown session, a missing
key. Skipped (exit 77) where grpcio, Python's protobuf or
the plugin is missing; deploy/install-deps.sh installs them.

    grpc_client_test.py --bin-dir DIR --source-dir DIR --work DIR
"""
import glob
import os
import shutil
import subprocess
import sys
import time

from tessera_server import (TOKEN, Checks, TesseraServer, missing, one_synthetic_worker,
                            test_arguments)

SKIPPED = 77
# A call answers in well under a second, a first frame within seconds; a
# loaded machine may take longer.
CALL_SECONDS = 30
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def generate_stubs(source_dir, out):
    """The API's and the health protocol's modules, generated into `out`. The
    health protocol's go to a folder of their own, imported as `health_pb2`:
    a `grpc` folder on the path would hide grpcio's own package."""
    api = os.path.join(source_dir, "api")
    health = os.path.join(api, "grpc", "health", "v1")
    shutil.rmtree(out, ignore_errors=True)
    for include, protos, folder in (
            (api, sorted(glob.glob(os.path.join(api, "tessera", "v1", "*.proto"))), "api"),
            (health, [os.path.join(health, "health.proto")], "health")):
        os.makedirs(os.path.join(out, folder))
        subprocess.run(["protoc", f"-I{include}", f"--python_out={out}/{folder}",
                        f"--grpc_out={out}/{folder}",
                        f"--plugin=protoc-gen-grpc={shutil.which('grpc_python_plugin')}",
                        *protos], check=True)
        sys.path.insert(0, os.path.join(out, folder))


def watch_frames(check, api, sessions, key, server):
    """WatchFrames of a continuous session: at most max_rate frames a second,
    each newer than the one before, the stream over after max_frames; a
    cancelled watch of an idle session lets go of the session's feed."""
    import grpc
    made = sessions.CreateSession(
        api.CreateSessionRequest(config="1-window", scene="sphere", width=64, height=48,
                                 continuous=True), metadata=key, timeout=CALL_SECONDS)
    # Its first frame drawn: the session's start is no part of the pace.
    sessions.GetFrame(api.GetFrameRequest(id=made.id, timeout_ms=20000), metadata=key,
                      timeout=CALL_SECONDS)
    rate, count = 20, 10
    started = time.monotonic()
    frames = list(sessions.WatchFrames(
        api.WatchFramesRequest(id=made.id, format="jpeg", max_rate=rate, max_frames=count),
        metadata=key, timeout=CALL_SECONDS))
    took = time.monotonic() - started
    numbers = [f.frame for f in frames]
    check(len(frames) == count and numbers == sorted(set(numbers)),
          f"WatchFrames: frames {numbers}, expected {count}, each newer")
    check(all(f.image.startswith(b"\xff\xd8") and f.content_type == "image/jpeg"
              and (f.width, f.height) == (64, 48) for f in frames),
          f"WatchFrames: not 64x48 JPEG: {[(f.content_type, f.width, f.height) for f in frames]}")
    # Each carries the newest report the server had: none newer than it.
    reported = [f.report.frame for f in frames if f.HasField("report")]
    check(reported and all(r <= f.frame for r, f in zip(reported, frames[-len(reported):])),
          f"WatchFrames: reports of frames {reported} with frames {numbers}")
    # The first frame comes at once, each later one a period after the one
    # before at the soonest: (count - 1) periods, less a scheduler's slack.
    check(took >= 0.9 * (count - 1) / rate,
          f"WatchFrames: {count} frames in {took:.3f} s, faster than {rate} a second")

    sessions.DeleteSession(api.DeleteSessionRequest(id=made.id), metadata=key,
                           timeout=CALL_SECONDS)

    # On demand: after its first frame the session renders nothing, so only
    # the cancel can end the watch.
    made = sessions.CreateSession(
        api.CreateSessionRequest(config="1-window", scene="sphere", width=64, height=48),
        metadata=key, timeout=CALL_SECONDS)
    stream = sessions.WatchFrames(api.WatchFramesRequest(id=made.id), metadata=key,
                                  timeout=CALL_SECONDS)
    next(stream)
    check(feeds(server) == 1, f"watching: {feeds(server)} frame feeds, expected 1")
    stream.cancel()
    deadline = time.monotonic() + CALL_SECONDS
    while feeds(server) != 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    check(feeds(server) == 0, "a cancelled WatchFrames still holds its feed")
    try:
        list(sessions.WatchFrames(api.WatchFramesRequest(id="s99"), metadata=key,
                                  timeout=CALL_SECONDS))
        check.fail("WatchFrames of no session succeeded")
    except grpc.RpcError as error:
        check(error.code() == grpc.StatusCode.NOT_FOUND, f"WatchFrames s99: {error.code()}")
    sessions.DeleteSession(api.DeleteSessionRequest(id=made.id), metadata=key,
                           timeout=CALL_SECONDS)


def watch_session(check, api, sessions, key):
    """WatchSession: the session at once, then its changes; the stream ends
    once the session has, its last message the ended session."""
    made = sessions.CreateSession(
        api.CreateSessionRequest(config="1-window", scene="sphere", width=64, height=48),
        metadata=key, timeout=CALL_SECONDS)
    watch = sessions.WatchSession(api.WatchSessionRequest(id=made.id), metadata=key,
                                  timeout=CALL_SECONDS)
    first = next(watch)
    check(first.session.id == made.id and first.session.state in ("starting", "running"),
          f"WatchSession: first {first.session.state}")
    sessions.DeleteSession(api.DeleteSessionRequest(id=made.id), metadata=key,
                           timeout=CALL_SECONDS)
    states = [first.session.state] + [m.session.state for m in watch]
    check(len(states) >= 2 and states[-1] == "closed" and "closed" not in states[:-1],
          f"WatchSession: states {states}, expected the last one closed")


def watch_splits(check, api, sessions, key):
    """WatchSession of a continuous session under a load equalizer (2D-3,
    its three channels on the worker's three pipes): its splits come with
    the session."""
    made = sessions.CreateSession(
        api.CreateSessionRequest(config="2D-3", scene="sphere", width=96, height=48,
                                 continuous=True), metadata=key, timeout=CALL_SECONDS)
    watch = sessions.WatchSession(api.WatchSessionRequest(id=made.id), metadata=key,
                                  timeout=CALL_SECONDS)
    split = next((m for m in watch if m.splits), None)
    watch.cancel()
    check(split is not None and all(split.splits.values()),
          f"WatchSession of 2D-3: no load equalizer's split: {split}")
    sessions.DeleteSession(api.DeleteSessionRequest(id=made.id), metadata=key,
                           timeout=CALL_SECONDS)


def feeds(server):
    """The server's frame feeds now, as /metrics counts them."""
    status, body = server.request("GET", "/metrics")
    for line in body.decode().splitlines():
        if line.startswith("tessera_frame_feeds "):
            return int(line.split()[1])
    raise RuntimeError(f"/metrics {status}: no tessera_frame_feeds")


def main():
    args = test_arguments(__doc__).parse_args()
    lacking = missing(("grpc", "google.protobuf"), ("protoc", "grpc_python_plugin"))
    if lacking:
        print(f"grpc_client_test: skipped: no {', '.join(lacking)} for {sys.executable} "
              "(deploy/install-deps.sh installs python3-grpcio, python3-protobuf and "
              "protobuf-compiler-grpc)")
        return SKIPPED
    import grpc
    generate_stubs(os.path.abspath(args.source_dir), os.path.join(args.work, "stubs"))
    from tessera.v1 import service_pb2 as api
    from tessera.v1 import service_pb2_grpc as api_grpc
    import health_pb2
    import health_pb2_grpc

    check = Checks("grpc_client_test")
    with TesseraServer(one_synthetic_worker(args.bin_dir) + ["--local-pipes", "3"],
                       args.work) as server:
        server.wait_for_alive_nodes(1)
        channel = grpc.insecure_channel(server.grpc)
        admin = [("authorization", f"Bearer {TOKEN}")]

        health = health_pb2_grpc.HealthStub(channel).Check(
            health_pb2.HealthCheckRequest(service="tessera.v1.Sessions"), timeout=CALL_SECONDS)
        check(health.status == health_pb2.HealthCheckResponse.SERVING, f"health: {health}")

        nodes = api_grpc.NodesStub(channel).ListNodes(api.ListNodesRequest(), metadata=admin,
                                                      timeout=CALL_SECONDS)
        check([n.name for n in nodes.nodes] == ["local-0"], f"ListNodes: {nodes}")

        application = api_grpc.ApplicationsStub(channel).CreateApplication(
            api.CreateApplicationRequest(name="notebook"), metadata=admin, timeout=CALL_SECONDS)
        check(application.api_key.startswith("tsk_"), f"CreateApplication: {application}")
        key = [("authorization", f"Bearer {application.api_key}")]
        sessions = api_grpc.SessionsStub(channel)

        made = sessions.CreateSession(
            api.CreateSessionRequest(config="1-window", scene="sphere", width=64, height=48),
            metadata=key, timeout=CALL_SECONDS)
        check(made.id and made.application == application.id, f"CreateSession: {made}")
        first = sessions.GetFrame(api.GetFrameRequest(id=made.id, timeout_ms=20000),
                                  metadata=key, timeout=CALL_SECONDS)
        check(first.image.startswith(PNG_SIGNATURE) and (first.width, first.height) == (64, 48)
              and first.content_type == "image/png",
              f"GetFrame: {first.content_type} {first.width}x{first.height} "
              f"{first.image[:8]!r}")

        moved = sessions.SetCamera(api.SetCameraRequest(id=made.id, azimuth=30), metadata=key,
                                   timeout=CALL_SECONDS)
        check(moved.frame > first.frame, f"SetCamera: frame {moved.frame} after {first.frame}")
        shown = sessions.GetFrame(
            api.GetFrameRequest(id=made.id, after=moved.frame - 1, timeout_ms=20000),
            metadata=key, timeout=CALL_SECONDS)
        check(shown.frame >= moved.frame and shown.image.startswith(PNG_SIGNATURE),
              f"GetFrame after the camera: frame {shown.frame}, camera's {moved.frame}")

        deleted = sessions.DeleteSession(api.DeleteSessionRequest(id=made.id), metadata=key,
                                         timeout=CALL_SECONDS)
        check(deleted.state == "closed", f"DeleteSession: {deleted}")

        watch_frames(check, api, sessions, key, server)
        watch_session(check, api, sessions, key)
        watch_splits(check, api, sessions, key)

        try:
            sessions.GetSession(api.GetSessionRequest(id="s99"), metadata=key,
                                timeout=CALL_SECONDS)
            check.fail("GetSession of no session succeeded")
        except grpc.RpcError as error:
            trailers = dict(error.trailing_metadata() or ())
            check(error.code() == grpc.StatusCode.NOT_FOUND and "s99" in error.details()
                  and trailers.get("tessera-field") == "id",
                  f"GetSession s99: {error.code()} {error.details()} {trailers}")
        try:
            sessions.ListSessions(api.ListSessionsRequest(), timeout=CALL_SECONDS)
            check.fail("ListSessions without a key succeeded")
        except grpc.RpcError as error:
            check(error.code() == grpc.StatusCode.UNAUTHENTICATED,
                  f"ListSessions without a key: {error.code()} {error.details()}")
        channel.close()
    return check.report("grpcio with generated stubs made a session, took its frames, "
                        "moved its camera, deleted it and watched frames and sessions over gRPC")


if __name__ == "__main__":
    sys.exit(main())

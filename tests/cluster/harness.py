"""What the cluster tests share: failures that say what was expected,
checks and waits that log as they pass, commands with a time limit, and the
pixel-for-pixel comparison of two images, and the `tessera` CLI as they
drive a server with it."""

import shlex
import subprocess
import time
from pathlib import Path


class Failure(Exception):
    pass


def log(text):
    # Wall-clock time, as in the server's and workers' logs beside it.
    print(time.strftime("%H:%M:%S"), text, flush=True)


def check(condition, what, detail=""):
    if not condition:
        raise Failure(what + (f"\n{detail}" if detail else ""))
    log(f"ok: {what}")


def wait_until(done, seconds, what, detail=lambda: ""):
    """Polls done() until it holds; a command of it that failed counts as
    not yet (a reply slow under load), and is told if time runs out."""
    deadline = time.monotonic() + seconds
    last = ""
    while time.monotonic() < deadline:
        try:
            if done():
                log(f"ok: {what}")
                return
        except Failure as failure:
            last = f"last try: {failure}\n"
        time.sleep(0.1)
    raise Failure(f"{what}: not within {seconds} s\n{last}{detail()}")


def run(argv, timeout=120, check_rc=True, env=None):
    try:
        result = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired as expired:
        raise Failure(f"`{shlex.join(argv)}` did not end within {timeout} s") from expired
    if check_rc and result.returncode != 0:
        raise Failure(f"`{shlex.join(argv)}` exited {result.returncode}:\n"
                      f"{result.stdout}{result.stderr}")
    return result


def error_logs(work, chars=4000):
    """The end of every *.err file in `work`: what a failure shows beside
    its own message."""
    return "".join(f"--- {p.name}\n{p.read_text(errors='replace')[-chars:]}"
                   for p in sorted(Path(work).glob("*.err")))


def event_kinds(session):
    """The kinds of a session's events, as GET /v1/sessions lists them, oldest first."""
    return [e.get("kind") for e in session.get("events", [])]


def same_pixels(a, b):
    """Whether two image files hold the same pixels, and idiff's report.
    idiff's default threshold (1e-6 of full scale) is below one step of an
    8-bit channel, so PASS means every channel of every pixel equal."""
    result = run(["idiff", str(a), str(b)], check_rc=False)
    return result.returncode == 0, result.stdout + result.stderr


class Client:
    """The `tessera` CLI against one server with the admin token: sessions of
    the checkout's configs and scenes in one window size and codecs, and
    their frames as PNG files in `work`. `runner(argv, timeout, check_rc)`
    runs a command where the client is (this host, a namespace); `logs()`
    is what a failed frame reports beside the CLI's error."""

    def __init__(self, runner, cli, url, key, source, work, window, codecs, frame_timeout_ms,
                 logs=lambda: ""):
        self.runner, self.command, self.url, self.key = runner, str(cli), url, key
        self.source, self.work = Path(source), Path(work)
        self.window, self.codecs, self.frame_timeout_ms = window, codecs, frame_timeout_ms
        self.logs = logs

    def cli(self, *argv, timeout=120, check_rc=True):
        return self.runner([self.command, *argv, "--url", self.url, "--api-key", self.key],
                           timeout, check_rc)

    def submit(self, config, scene, *flags):
        """The new session's id."""
        reply = self.cli("submit", str(self.source / "configs" / config), "--scene",
                         str(self.source / "configs/scenes" / scene), "--window", self.window,
                         *self.codecs, *flags)
        return reply.stdout.split("\n")[0].strip()

    def frame(self, session_id, name, *flags):
        """The PNG file of the session's next frame, and what the CLI said."""
        path = self.work / f"{name}.png"
        reply = self.cli("frame", session_id, "-o", str(path),
                         "--timeout-ms", str(self.frame_timeout_ms), *flags,
                         timeout=self.frame_timeout_ms / 1000 + 30, check_rc=False)
        if reply.returncode != 0:
            raise Failure(f"frame of {session_id}: {reply.stderr}\n{self.logs()}")
        return path, reply.stdout

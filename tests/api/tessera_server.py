"""A tessera-server for the API tests: started on free ports, its HTTP URL and
its gRPC address read from what it prints, stopped with SIGTERM (so that it stops its agents) and
killed when that takes too long, whatever the test did."""

import argparse
import importlib.util
import json
import os
import shutil
import selectors
import signal
import subprocess
import time
import urllib.error
import urllib.request

# The bearer token of every request the API tests make.
TOKEN = "tessera-test-admin-token"


def test_arguments(doc):
    """The arguments every API test takes: --bin-dir, --source-dir, --work;
    `doc` (the test's docstring) describes it."""
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    parser.add_argument("--bin-dir", required=True)
    parser.add_argument("--source-dir", required=True)
    parser.add_argument("--work", required=True)
    return parser


def missing(modules=(), tools=()):
    """The Python modules and the programs on the PATH, of those named, that
    this machine lacks."""
    return ([m for m in modules if importlib.util.find_spec(m) is None]
            + [t for t in tools if not shutil.which(t)])


def buf_argument(parser):
    """Adds --buf, the buf program: the PATH's, else where
    deploy/install-deps.sh builds it."""
    parser.add_argument("--buf", default=shutil.which("buf") or "/var/cache/tessera/tools/bin/buf")


def buf_missing(test, buf):
    """Why `test` is skipped where `buf` is no program; None where it is."""
    if os.access(buf, os.X_OK):
        return None
    return f"{test}: skipped: no buf at {buf} (deploy/install-deps.sh installs it where Go is)"


def one_synthetic_worker(bin_dir):
    """The command line of a server on free ports with one local agent of the
    synthetic backend and TOKEN as its admin token."""
    return [os.path.join(bin_dir, "tessera-server"), "--workers", "tcp://127.0.0.1:0",
            "--listen", "127.0.0.1:0", "--local-workers", "1", "--local-backend", "synthetic",
            "--admin-token", TOKEN]


class Checks:
    """What a test found wrong, reported together at its end."""

    def __init__(self, test):
        self.test = test
        self.failures = []

    def __call__(self, condition, what):
        if not condition:
            self.failures.append(what)

    def fail(self, what):
        self.failures.append(what)

    def report(self, passed):
        """The test's exit status, each failure printed, or `passed`."""
        for failure in self.failures:
            print(f"{self.test}: FAILED:", failure)
        if not self.failures:
            print(f"{self.test}: {passed}")
        return 1 if self.failures else 0


# Starting agents takes seconds on a loaded two-core machine; these bound
# waits that normally end within 5 s.
STARTUP_SECONDS = 60
STOP_SECONDS = 10


class TesseraServer:
    def __init__(self, argv, folder):
        """argv: the server's command line, listening on 127.0.0.1:0;
        folder: where its stderr goes."""
        self.argv = argv
        self.folder = folder
        self.process = None
        self.url = None
        self.grpc = None  # HOST:PORT

    def __enter__(self):
        os.makedirs(self.folder, exist_ok=True)
        self.log_path = os.path.join(self.folder, "server.err")
        with open(self.log_path, "wb") as log:
            self.process = subprocess.Popen(self.argv, stdout=subprocess.PIPE, stderr=log)
        try:
            self.url, self.grpc = self._read_addresses()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc):
        self.stop()
        return False

    def _read_addresses(self):
        # The server prints `workers: tcp://...`, `http: http://HOST:PORT`,
        # then `grpc: HOST:PORT`.
        selector = selectors.DefaultSelector()
        selector.register(self.process.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + STARTUP_SECONDS
        text = b""
        while b"\ngrpc: " not in text or not text.endswith(b"\n"):
            left = deadline - time.monotonic()
            if left <= 0 or not selector.select(left):
                raise RuntimeError(
                    f"no 'http: URL' and 'grpc: ADDRESS' lines within {STARTUP_SECONDS} s; "
                    f"printed {text!r}\n" + self.log())
            chunk = os.read(self.process.stdout.fileno(), 4096)
            if not chunk:
                raise RuntimeError(
                    f"server exited ({self.process.wait()}) before its 'grpc: ADDRESS' line; "
                    f"printed {text!r}\n" + self.log())
            text += chunk

        def line(name):
            start = text.index(b"\n" + name + b": ") + len(name) + 3
            return text[start:].split(b"\n")[0].decode()
        return line(b"http"), line(b"grpc")

    def log(self):
        with open(self.log_path, errors="replace") as log:
            return log.read()

    def alive(self):
        return self.process.poll() is None

    def stop(self):
        """The exit status after SIGTERM; the server is killed when it has not
        exited within STOP_SECONDS."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(STOP_SECONDS)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process.stdout.close()
        return self.process.returncode

    def request(self, method, path, body=None, timeout=30):
        """(status, body bytes) of one request with the bearer token."""
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(self.url + path, data=data, method=method)
        request.add_header("Authorization", f"Bearer {TOKEN}")
        try:
            with urllib.request.urlopen(request, timeout=timeout) as response:
                return response.status, response.read()
        except urllib.error.HTTPError as error:
            return error.code, error.read()

    def wait_for_alive_nodes(self, count):
        deadline = time.monotonic() + STARTUP_SECONDS
        while time.monotonic() < deadline:
            status, body = self.request("GET", "/v1/nodes")
            if status == 200:
                nodes = json.loads(body)["nodes"]
                if sum(node["state"] == "alive" for node in nodes) == count:
                    return
            time.sleep(0.05)
        raise RuntimeError(
            f"not {count} alive nodes within {STARTUP_SECONDS} s: "
            f"{self.request('GET', '/v1/nodes')}\n" + self.log())

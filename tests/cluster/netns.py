"""Hosts as network namespaces: a switch (a bridge in a namespace of its
own), hosts whose eth0 is a port of it, links that can be cut and restored,
processes started inside a host, and their removal at the end whatever
happened. A run killed before that leaves names with a dead process id in
them, which remove_stale_namespaces() removes.

Needs root and `ip netns` (iproute2).
"""

import ctypes
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

from harness import log, run

PREFIX = "tessera-cluster-"
# setns(2)'s flag for a network namespace, from <sched.h>.
CLONE_NEWNET = 0x40000000


def pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def namespaces():
    listing = run(["ip", "netns", "list"]).stdout
    return [line.split()[0] for line in listing.splitlines() if line.strip()]


def remove_namespace(name):
    # Deleting a namespace does not end the processes inside it.
    pids = run(["ip", "netns", "pids", name], check_rc=False).stdout.split()
    # This process too, where it entered the namespace.
    for pid in (p for p in pids if int(p) != os.getpid()):
        try:
            os.kill(int(pid), signal.SIGKILL)
        except ProcessLookupError:
            pass
    run(["ip", "netns", "delete", name], check_rc=False)


def remove_stale_namespaces():
    pattern = re.compile(re.escape(PREFIX) + r"(\d+)-")
    for name in namespaces():
        match = pattern.match(name)
        if match and not pid_alive(int(match.group(1))):
            log(f"removing stale namespace {name}")
            remove_namespace(name)


def preflight():
    """Why the namespace tests cannot run here, or None."""
    if os.geteuid() != 0:
        return "needs root to make network namespaces (CI runs as root)"
    for tool, package in (("ip", "iproute2"), ("idiff", "openimageio-tools")):
        if not shutil.which(tool):
            return f"no `{tool}`: deploy/install-deps.sh installs {package}"
    probe = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    if probe.returncode != 0:
        return f"`ip netns` is not available: {probe.stderr.strip()}"
    return None


class Cluster:
    """The namespaces, links and processes of one run; close() removes them."""

    def __init__(self, bin_dir, work):
        self.bin = Path(bin_dir)
        self.work = work
        self.run_id = f"{PREFIX}{os.getpid()}"
        self.switch = f"{self.run_id}-switch"
        self.created = []
        self.processes = []

    def namespace(self, host):
        return f"{self.run_id}-{host}"

    def add_switch(self):
        run(["ip", "netns", "add", self.switch])
        self.created.append(self.switch)
        run(["ip", "-n", self.switch, "link", "set", "lo", "up"])
        run(["ip", "-n", self.switch, "link", "add", "bridge", "type", "bridge"])
        run(["ip", "-n", self.switch, "link", "set", "bridge", "up"])

    def build(self, hosts):
        """The switch and a host for each name: address of `hosts`."""
        self.add_switch()
        for host, address in hosts.items():
            self.add_host(host, address)
        log(f"ok: namespaces {self.run_id}-{{switch,{','.join(hosts)}}}")

    def add_host(self, host, address):
        """A namespace whose eth0 has `address`, its peer (named after the
        host) a port of the switch's bridge."""
        name = self.namespace(host)
        run(["ip", "netns", "add", name])
        self.created.append(name)
        run(["ip", "-n", name, "link", "set", "lo", "up"])
        run(["ip", "-n", self.switch, "link", "add", host, "type", "veth",
             "peer", "name", "eth0", "netns", name])
        run(["ip", "-n", self.switch, "link", "set", host, "master", "bridge", "up"])
        run(["ip", "-n", name, "addr", "add", f"{address}/24", "dev", "eth0"])
        run(["ip", "-n", name, "link", "set", "eth0", "up"])

    def cut(self, host):
        # The switch's port goes down: the host keeps running, its sockets
        # open, with no carrier, as a machine whose cable was pulled.
        run(["ip", "-n", self.switch, "link", "set", host, "down"])

    def restore(self, host):
        # The cable plugged back: the same port, so the same addresses on
        # both sides, and connections that outlived the cut go on.
        run(["ip", "-n", self.switch, "link", "set", host, "up"])

    def enter(self, host):
        """Moves this process (one thread, before it starts any) into the
        host's namespace: its sockets are the host's from then on; `ip`
        and start() reach the other hosts by name still."""
        libc = ctypes.CDLL(None, use_errno=True)
        descriptor = os.open(f"/run/netns/{self.namespace(host)}", os.O_RDONLY)
        try:
            if libc.setns(descriptor, CLONE_NEWNET) != 0:
                error = ctypes.get_errno()
                raise OSError(error, f"setns into {self.namespace(host)}: {os.strerror(error)}")
        finally:
            os.close(descriptor)

    def start(self, host, tag, argv, env=None):
        """A process in the host's namespace, its output in work/TAG.out and
        TAG.err. `ip netns exec` executes argv in its own place, so the
        process's pid is argv's."""
        out = open(self.work / f"{tag}.out", "a")
        err = open(self.work / f"{tag}.err", "a")
        process = subprocess.Popen(["ip", "netns", "exec", self.namespace(host)] + argv,
                                   stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                   env=dict(os.environ, **(env or {})))
        self.processes.append((process, out, err))
        return process

    def exec(self, host, argv, timeout=120, check_rc=True):
        return run(["ip", "netns", "exec", self.namespace(host)] + argv, timeout, check_rc)

    def close(self):
        for process, _, _ in self.processes:
            if process.poll() is None:
                process.terminate()
        deadline = time.monotonic() + 5
        for process, out, err in self.processes:
            try:
                process.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            out.close()
            err.close()
        for name in reversed(self.created):
            remove_namespace(name)
        left = [name for name in namespaces() if name.startswith(self.run_id + "-")]
        if left:
            log(f"namespaces left behind: {left}")

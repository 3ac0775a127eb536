"""The cluster that deploy/docker-compose.yml and deploy/kubernetes/ describe
and that netns_cluster_test.py runs: one tessera-server, render workers that
join it. The deployment tests check their files against these arguments and
the network-namespace test starts its processes with them, so a port, a
backend or a flag changed in one place and not the other fails a test.
"""

# Where agents join (the server's ZeroMQ control endpoint).
WORKERS_PORT = 7000
# The HTTP API and the page.
HTTP_PORT = 8080
# The API over gRPC.
GRPC_PORT = 9090
# Mesa's software rasterizer: every host has it, GPU or not. The GPU overlay
# of the Kubernetes manifests switches to egl, which reaches the GPU's driver.
WORKER_BACKEND = "osmesa"
GPU_WORKER_BACKEND = "egl"
WORKER_PIPES = 1
# The server's state directory in a deployment: a volume there. The tests
# start from no state and run the server without it.
DATA_DIR = "/var/lib/tessera"
DATA_ARGS = ["--data", DATA_DIR]
# The data sets (deploy/fetch-data.sh): one host folder, mounted read-only
# here into the server, which checks a session's scene files, and every
# worker, which reads them. No image carries them.
DATA_SETS = "/var/cache/tessera/data"


def server_args(bind_host, advertise):
    """tessera-server's arguments: agents join on bind_host, render clients
    send final images to advertise (an address every worker reaches)."""
    return [
        "--workers", f"tcp://{bind_host}:{WORKERS_PORT}",
        "--advertise", advertise,
        "--listen", f"{bind_host}:{HTTP_PORT}",
        "--grpc-listen", f"{bind_host}:{GRPC_PORT}",
    ]


def worker_args(server_host, name, advertise, backend=WORKER_BACKEND, pipes=WORKER_PIPES):
    """tessera-worker's arguments: join the server at server_host as agent
    `name`; peers and the server reach its render clients at advertise."""
    return [
        "join", f"tcp://{server_host}:{WORKERS_PORT}",
        "--name", name,
        "--advertise", advertise,
        "--pipes", str(pipes),
        "--backend", backend,
    ]

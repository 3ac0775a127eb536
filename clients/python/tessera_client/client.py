"""A connection to a tessera-server's gRPC port and the calls every session
shares: the key in each call's metadata, a deadline on each, errors as
TesseraError."""
import grpc

from tessera.v1 import service_pb2 as api
from tessera.v1 import service_pb2_grpc as api_grpc

# A frame message carries a whole encoded image: far beyond gRPC's default
# 4 MiB for a large window's PNG.
MAX_MESSAGE_BYTES = 256 << 20
# Every call but a stream answers within this; a frame wait says its own.
CALL_SECONDS = 30.0


class TesseraError(Exception):
    """An error the server answered with: its gRPC code's name as the API
    writes it ("not_found"), the message, and the request field at fault,
    where the server named one."""

    def __init__(self, code, message, field=""):
        super().__init__(f"{code}: {message}" + (f" (field {field})" if field else ""))
        self.code, self.message, self.field = code, message, field

    @classmethod
    def of(cls, error):
        trailers = dict(error.trailing_metadata() or ())
        return cls(error.code().name.lower(), error.details() or "", trailers.get("tessera-field", ""))


def _address(url):
    """HOST:PORT of "HOST:PORT" or "grpc://HOST:PORT"."""
    if url.startswith("grpc://"):
        url = url[len("grpc://"):]
    if "://" in url or "/" in url or ":" not in url:
        raise ValueError(f"url {url!r}: expected HOST:PORT or grpc://HOST:PORT, the server's "
                         "`grpc:` line")
    return url


class Client:
    """The server at `url` (its `grpc:` line, HOST:PORT) with `api_key`, an
    application's key or the admin token."""

    def __init__(self, url, api_key, timeout=CALL_SECONDS):
        self.channel = grpc.insecure_channel(_address(url), options=[
            ("grpc.max_receive_message_length", MAX_MESSAGE_BYTES)])
        self.metadata = (("authorization", f"Bearer {api_key}"),)
        self.timeout = timeout
        self.sessions_stub = api_grpc.SessionsStub(self.channel)
        self.nodes_stub = api_grpc.NodesStub(self.channel)

    def close(self):
        self.channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def call(self, method, request, timeout=None):
        """One unary call of a stub's method, its error a TesseraError."""
        try:
            return method(request, metadata=self.metadata, timeout=timeout or self.timeout)
        except grpc.RpcError as error:
            raise TesseraError.of(error) from None

    def stream(self, method, request):
        """A server stream's messages as they come; cancelled when the
        iterator is closed or collected."""
        call = method(request, metadata=self.metadata)
        try:
            yield from call
        except grpc.RpcError as error:
            if error.code() != grpc.StatusCode.CANCELLED:
                raise TesseraError.of(error) from None
        finally:
            call.cancel()

    def create_session(self, config="", scene="", *, config_text="", width=0, height=0,
                       continuous=False, orbit_degrees_per_frame=0.0, codec="", latency=None,
                       reservation="", wait=False, share_pipes=False, camera=""):
        """A new session of a sample config (or `config_text`) showing a
        sample scene; the arguments are CreateSessionRequest's fields."""
        from .session import Session
        request = api.CreateSessionRequest(
            config=config, config_text=config_text, scene=scene, width=width, height=height,
            continuous=continuous, orbit_degrees_per_frame=orbit_degrees_per_frame, codec=codec,
            reservation=reservation, wait=wait, share_pipes=share_pipes, camera=camera)
        if latency is not None:
            request.latency = latency
        return Session(self, self.call(self.sessions_stub.CreateSession, request))

    def session(self, id):
        """The session `id`, as the server has it now."""
        from .session import Session
        return Session(self, self.call(self.sessions_stub.GetSession, api.GetSessionRequest(id=id)))

    def sessions(self):
        """Every session this key may see."""
        from .session import Session
        listed = self.call(self.sessions_stub.ListSessions, api.ListSessionsRequest())
        return [Session(self, info) for info in listed.sessions]

    def nodes(self):
        """The nodes (agents) and their pipes."""
        return list(self.call(self.nodes_stub.ListNodes, api.ListNodesRequest()).nodes)

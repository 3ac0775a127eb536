"""Tessera's API over gRPC for Python programs.

    from tessera_client import Client
    client = Client("127.0.0.1:9090", api_key="tsk_...")
    session = client.create_session(config="1-window", scene="sphere", width=640, height=480)
    image = session.frame()               # a NumPy array, height x width x 3
    session.camera.orbit(azimuth=30)
    for frame in session.watch_frames(max_frames=10):
        ...
    session.delete()
"""
from .client import Client, TesseraError
from .session import Camera, Frame, Session

__all__ = ["Camera", "Client", "Frame", "Session", "TesseraError"]

"""A session: its frames as NumPy arrays, one at a time or as a stream, its
camera, and a view of it in Jupyter."""
import io
import threading
from dataclasses import dataclass

import numpy as np
from PIL import Image

from tessera.v1 import config_pb2
from tessera.v1 import service_pb2 as api


def decode(image):
    """An encoded PNG or JPEG as height x width x 3 uint8."""
    with Image.open(io.BytesIO(image)) as picture:
        return np.asarray(picture.convert("RGB"))


@dataclass(frozen=True)
class Frame:
    number: int
    width: int
    height: int
    content_type: str
    encoded: bytes
    interactive: bool = False  # drawn at the session's interactive quality
    # Where the frame came over a watch: the newest frame report the server
    # had as it was sent (a FrameReportSummary; its `frame` says which).
    report: object = None

    @property
    def image(self):
        """The frame as height x width x 3 uint8, decoded when asked."""
        return decode(self.encoded)


class Camera:
    """A session's camera; each move returns the number of the first frame
    that shows it."""

    def __init__(self, session):
        self.session = session

    def _set(self, **fields):
        request = api.SetCameraRequest(id=self.session.id, **fields)
        client = self.session.client
        return client.call(client.sessions_stub.SetCamera, request).frame

    def orbit(self, azimuth=0.0, elevation=0.0):
        """Turns the camera `azimuth` degrees about the view up and
        `elevation` about the axis to the right, around the focal point."""
        return self._set(azimuth=azimuth, elevation=elevation)

    def zoom(self, factor):
        """Divides the distance to the focal point by `factor`."""
        return self._set(zoom=factor)

    def look(self, position, focal_point, view_up=(0.0, 1.0, 0.0)):
        """Places the camera: three (x, y, z) each."""
        def vec(v):
            return config_pb2.Vec3(x=v[0], y=v[1], z=v[2])
        return self._set(position=vec(position), focal_point=vec(focal_point),
                         view_up=vec(view_up))


class Session:
    def __init__(self, client, info):
        self.client = client
        self.info = info  # the Session message as last fetched
        self.id = info.id
        self.camera = Camera(self)

    def __repr__(self):
        return f"Session({self.id!r}, state={self.info.state!r}, config={self.info.config!r})"

    def refresh(self):
        """The session as the server has it now (also kept in `info`)."""
        stub = self.client.sessions_stub
        self.info = self.client.call(stub.GetSession, api.GetSessionRequest(id=self.id))
        return self.info

    def frame_message(self, after=None, timeout=10.0, format="png", quality=0):
        """The newest frame as a Frame, or with `after` the first one newer
        than that, waiting at most `timeout` seconds for it."""
        request = api.GetFrameRequest(id=self.id, timeout_ms=int(timeout * 1000),
                                      format=format, quality=quality)
        if after is not None:
            request.after = after
        got = self.client.call(self.client.sessions_stub.GetFrame, request,
                               timeout=timeout + self.client.timeout)
        return Frame(got.frame, got.width, got.height, got.content_type, got.image)

    def frame(self, after=None, timeout=10.0):
        """The newest frame (or the first newer than `after`) as a
        height x width x 3 uint8 array, from its PNG: exact pixels."""
        return self.frame_message(after, timeout).image

    def watch_frames(self, max_frames=0, max_rate=0.0, format="jpeg", quality=90):
        """The session's frames as they are finished, as Frames: the newest
        each time the loop asks for the next, at most `max_rate` a second and
        `max_frames` in all (0: until the session ends). Closing the
        iterator (or leaving the loop) cancels the stream."""
        request = api.WatchFramesRequest(id=self.id, format=format, quality=quality,
                                         max_rate=max_rate, max_frames=max_frames)
        messages = self.client.stream(self.client.sessions_stub.WatchFrames, request)
        try:
            for got in messages:
                yield Frame(got.frame, got.width, got.height, got.content_type, got.image,
                            got.interactive, got.report if got.HasField("report") else None)
        finally:
            messages.close()

    def render(self, count=1):
        """Asks for `count` more frames (an on-demand session)."""
        stub = self.client.sessions_stub
        self.info = self.client.call(stub.RenderFrames,
                                     api.RenderFramesRequest(id=self.id, count=count))
        return self.info

    def stats(self):
        """The last frames' per-stage times."""
        stub = self.client.sessions_stub
        return self.client.call(stub.GetStats, api.GetStatsRequest(id=self.id))

    def delete(self):
        """Ends the session and frees its pipes."""
        stub = self.client.sessions_stub
        self.info = self.client.call(stub.DeleteSession, api.DeleteSessionRequest(id=self.id))
        return self.info

    def show(self, max_rate=15.0):
        """An ipywidgets Image that follows the session's frames (JPEG, at
        most `max_rate` a second) on a thread of its own until the session
        ends or the widget is closed; the notebook shows it."""
        import ipywidgets
        widget = ipywidgets.Image(format="jpeg")
        widget.layout.max_width = "100%"
        frames = self.watch_frames(max_rate=max_rate)

        def follow():
            try:
                for frame in frames:
                    if widget.comm is None:  # closed
                        break
                    widget.value = frame.encoded
            finally:
                frames.close()

        widget.follower = threading.Thread(target=follow, daemon=True,
                                           name=f"tessera-show-{self.id}")
        widget.follower.start()
        return widget

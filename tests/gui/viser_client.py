"""A minimal viser client speaking the browser's wire protocol (msgpack messages over the
websocket, viser's version as the subprotocol): what a browser tab sends, without rendering
anything. Used where a test needs a client the server treats as a browser: one that never
reads (a stuck tab), one that sends a gizmo's drag messages, or one that reads what a new page
is sent (:meth:`WireClient.replay`)."""

from __future__ import annotations

import time

import msgspec
import viser
import zstandard
from websockets.sync.client import connect


class WireClient:
    """``WireClient(port)`` connects and announces its camera, as a page does when it has loaded
    (viser counts a client as connected from its first camera message)."""

    def __init__(self, port: int, host: str = "127.0.0.1"):
        self.connected_at = time.monotonic()
        self.socket = connect(f"ws://{host}:{port}/", subprotocols=[f"viser-v{viser.__version__}"],
                              max_size=None)
        self.send("ViewerCameraMessage", wxyz=(1.0, 0.0, 0.0, 0.0), position=(3.0, 3.0, 2.0), fov=1.0,
                  near=0.01, far=100.0, image_height=600, image_width=800, look_at=(0.0, 0.0, 0.5),
                  up_direction=(0.0, 0.0, 1.0))

    def send(self, message_type: str, **fields) -> None:
        self.socket.send(msgspec.msgpack.encode({"type": message_type, **fields}))

    def drag(self, name: str, poses: list[tuple[tuple[float, ...], tuple[float, ...]]], pause_s: float = 0.15) -> None:
        """A transform gizmo's drag as the browser reports it: start, one update per
        ``(wxyz, position)``, end (``TransformControls*Message``, dispatched to ``on_update``).
        ``pause_s`` between messages, as a mouse moves: viser runs each callback on its thread
        pool, so updates sent at once could finish out of order."""
        self.send("TransformControlsDragStartMessage", name=name)
        for wxyz, position in poses:
            time.sleep(pause_s)
            self.send("TransformControlsUpdateMessage", name=name, wxyz=tuple(map(float, wxyz)),
                      position=tuple(map(float, position)))
        time.sleep(pause_s)
        self.send("TransformControlsDragEndMessage", name=name)

    def receive(self, timeout: float = 30.0) -> list[dict]:
        """The messages of the next window the server sends (viser's wire format: sizes, a
        zstd-compressed msgpack header, raw buffers); a numpy array's placeholder gets its
        size in bytes as ``nbytes``."""
        raw = self.socket.recv(timeout=timeout)
        size, compressed = int.from_bytes(raw[:8], "little"), int.from_bytes(raw[8:16], "little")
        header = msgspec.msgpack.decode(zstandard.ZstdDecompressor().decompress(raw[16:16 + compressed],
                                                                               max_output_size=size))
        lengths = header["binaryBufferLengths"]

        def sized(value):
            if isinstance(value, dict):
                if "__binary_index" in value and "dtype" in value:
                    return {**value, "nbytes": lengths[value["__binary_index"]]}
                return {key: sized(item) for key, item in value.items()}
            if isinstance(value, list):
                return [sized(item) for item in value]
            return value

        return [sized(message) for message in header["messages"]]

    def replay(self, timeout: float = 120.0) -> tuple[list[dict], float]:
        """What the server sends a new page before its live traffic (up to viser's
        ``ReplayDoneMessage``), and how many seconds after connecting it was all there."""
        messages = []
        deadline = time.monotonic() + timeout
        while True:
            window = self.receive(timeout=max(0.1, deadline - time.monotonic()))
            for message in window:
                if message["type"] == "ReplayDoneMessage":
                    return messages, time.monotonic() - self.connected_at
                messages.append(message)

    def close(self) -> None:
        self.socket.close()

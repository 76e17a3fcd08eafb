"""The 3D workbench through the API's door against its own port (``workbench bench gui-proxy``).

It starts ``workbench serve`` and connects three clients speaking viser's wire protocol: A
on the GUI's own port changes an input (the Plan tab's seed), and the server hands the change
to every other browser; B reads it on the GUI's own port, C through the API port's ``/gui``
relay (:mod:`workbench.server.api.gui_proxy`). The latency from A's message to B's and to C's
copy is timed for ``updates`` changes, B and C in turn; the medians differ by what the relay
adds. (viser sends its messages in batches a frame apart, hence the 16 ms or so of both.)
"""

from __future__ import annotations

import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time

import httpx
import msgspec
import viser
import zstandard
from websockets.sync.client import connect

START_TIMEOUT_S = 600.0


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class _Client:
    """A client as a browser tab is one: it announces its camera, then reads viser's batches
    (8-byte sizes, a zstd-compressed msgpack batch, binary buffers)."""

    def __init__(self, url: str):
        self.socket = connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None)
        self._decompress = zstandard.ZstdDecompressor()
        self.send({"type": "ViewerCameraMessage", "wxyz": (1.0, 0.0, 0.0, 0.0), "position": (3.0, 3.0, 2.0),
                   "fov": 1.0, "near": 0.01, "far": 100.0, "image_height": 600, "image_width": 800,
                   "look_at": (0.0, 0.0, 0.5), "up_direction": (0.0, 0.0, 1.0)})

    def send(self, message: dict) -> None:
        self.socket.send(msgspec.msgpack.encode(message))

    def messages(self, seconds: float):
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            try:
                raw = self.socket.recv(timeout=left)
            except TimeoutError:
                return
            size = int.from_bytes(raw[8:16], "little")
            yield from msgspec.msgpack.decode(self._decompress.decompress(raw[16:16 + size]))["messages"]

    def close(self) -> None:
        self.socket.close()


def _seed_input(client: _Client) -> tuple[str, type]:
    """The Plan tab's seed input: its id, and the type of its value (a checked field is a
    text input, whose value is the text)."""
    kinds = {"GuiNumberMessage": int, "GuiTextMessage": str}
    for message in client.messages(10.0):
        if message.get("type") in kinds and message.get("props", {}).get("label") == "Seed":
            return message["uuid"], kinds[message["type"]]
    raise RuntimeError("the Plan tab's seed input did not arrive")


def run_gui_proxy_benchmark(updates: int = 200, progress=None) -> dict:
    port, gui_port = _free_port(), _free_port()
    with tempfile.TemporaryDirectory(prefix="workbench-gui-proxy-") as data:
        server = subprocess.Popen(
            [sys.executable, "-m", "workbench.cli", "serve", "--port", str(port), "--gui-port", str(gui_port),
             "--data-dir", data, "--jobs", "1", "--log-level", "warning"],
            env=dict(os.environ), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + START_TIMEOUT_S
            while not _gui_ready(port):
                if time.monotonic() > deadline or server.poll() is not None:
                    raise RuntimeError("workbench serve did not open its 3D workbench")
                time.sleep(0.2)
            sender = _Client(f"ws://127.0.0.1:{gui_port}/")
            seed, kind = _seed_input(sender)
            readers = {"gui port": _Client(f"ws://127.0.0.1:{gui_port}/"),
                       "api port /gui": _Client(f"ws://127.0.0.1:{port}/gui")}
            for reader in readers.values():
                for _ in reader.messages(2.0):
                    pass
            latency = {name: [] for name in readers}
            value = 1000
            for n in range(updates):
                if progress is not None:
                    progress(n, updates, "updates")
                order = list(readers) if n % 2 == 0 else list(reversed(readers))
                for name in order:
                    value += 1
                    started = time.perf_counter()
                    sender.send({"type": "GuiUpdateMessage", "uuid": seed, "updates": {"value": kind(value)}})
                    for message in readers[name].messages(5.0):
                        if message.get("uuid") == seed and message.get("updates", {}).get("value") == kind(value):
                            latency[name].append(time.perf_counter() - started)
                            break
                    for other in readers.values():     # what the other reader got meanwhile
                        for _ in other.messages(0.02):
                            pass
            for client in (sender, *readers.values()):
                client.close()
        finally:
            server.terminate()
            server.wait(15)
    rows = {name: {"updates": len(times), "median_ms": round(1e3 * statistics.median(times), 3),
                   "p95_ms": round(1e3 * sorted(times)[int(0.95 * (len(times) - 1))], 3)}
            for name, times in latency.items()}
    return {"updates": updates, "readers": rows,
            "added_by_relay_ms": round(rows["api port /gui"]["median_ms"] - rows["gui port"]["median_ms"], 3)}


def _gui_ready(port: int) -> bool:
    try:
        return bool(httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=2).json()["gui"]["ready"])
    except (httpx.HTTPError, ValueError, KeyError):
        return False


def format_report(report: dict) -> str:
    lines = [f"3D workbench: a GUI change reaching another browser ({report['updates']} changes, in turn)",
             f"  {'read on':<16} {'median ms':>10} {'p95 ms':>8}"]
    for name, row in report["readers"].items():
        lines.append(f"  {name:<16} {row['median_ms']:>10.2f} {row['p95_ms']:>8.2f}")
    lines.append(f"  the relay adds {report['added_by_relay_ms']:.2f} ms at the median")
    return "\n".join(lines)

"""Benchmarks of the 3D workbench with a real browser (Debian's chromium via Playwright).

``python -m workbench.gui.bench [--rounds 3] [--json]`` measures, in one process that runs
the engine and the GUI as ``workbench serve`` does:

* planning throughput (collision checks per second of planning) of plan jobs with one
  browser watching the live growth versus headless (no browser connected), alternating
  blocks of runs with the same seeds, on a KR16 problem without a solution (the
  ``kr16_cell_pillar`` cell with a plate that stops axis 1, so the planner grows for its whole
  time limit) and on Justin's ``justin_wall_1.0`` with PRM* set to improve its roadmap until
  the time limit;
* a large tree (20,000 edges) reaching the browser: how long after the job ended the
  browser shows the final count (the chunks are sent before that text, in order);
* the latency of a click while a job runs and its trees have 20,000 edges, measured in the
  browser: from ``Go to goal`` / ``Go to start`` to the server's answer reaching the page's
  websocket, to the joint value changing in the page, and to the end of the frame that shows it.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import socket
import statistics
import sys
import tempfile
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
BLOCKED = "bench_kr16_blocked"
VIEWPORT = {"width": 1400, "height": 850}
JUSTIN = "justin_wall_1.0"
JUSTIN_OPTIONS = '{"improve_samples": null}'  # PRM* keeps improving its roadmap until the time limit

# click a button and wait until joint A1's value changes in the page; returns the page's clock
# (ms since the epoch) at the click, at the change and after the next frame (the frame that
# shows the change: a task queued from requestAnimationFrame runs after that frame's main-thread
# work, WebGL read-back included); null after 10 s
_CLICK_LATENCY_JS = """
async ([button, joint]) => {
  const now = () => performance.timeOrigin + performance.now();
  const label = [...document.querySelectorAll('label')].find(l => l.textContent.trim() === joint);
  let row = label;
  while (row && !row.querySelector('input[inputmode=decimal]')) row = row.parentElement;
  const input = row.querySelector('input[inputmode=decimal]');
  const before = input.value;
  const target = [...document.querySelectorAll('button')].find(b => b.textContent.trim() === button);
  const clicked = now();
  target.click();
  while (input.value === before) {
    await new Promise(resolve => setTimeout(resolve, 1));
    if (now() - clicked > 10000) return null;
  }
  const changed = now();
  await new Promise(resolve => requestAnimationFrame(() => setTimeout(resolve, 0)));
  return [clicked, changed, now()];
}
"""


def decode_viser_frame(payload: bytes) -> list[dict]:
    """The messages of one websocket frame viser sent (zstd-compressed msgpack after two
    little-endian sizes; binary arrays follow uncompressed and are not decoded)."""
    import msgspec
    import zstandard

    size, packed = int.from_bytes(payload[:8], "little"), int.from_bytes(payload[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(payload[16:16 + packed], max_output_size=size)
    return msgspec.msgpack.decode(inner)["messages"]


def zstd_error() -> type[Exception]:
    import zstandard

    return zstandard.ZstdError


class AnswerClock:
    """When websocket frames that update a GUI element reach the browser: Playwright reports
    each frame the page's websocket receives (viser's socket lives in a web worker, whose
    thread a busy page does not block), stamped here on arrival (``time.time()``, the clock
    ``performance.timeOrigin + performance.now()`` follows in the page). The stamp is late by
    the way through Playwright's driver, a few ms while the sync API waits in a call."""

    def __init__(self, page):
        self.frames: list[tuple[float, set[str]]] = []  # (arrival ms, uuids of GUI updates)
        page.on("websocket", lambda socket: socket.on("framereceived", self._received))

    def _received(self, payload) -> None:
        arrived = 1000.0 * time.time()
        if isinstance(payload, str):
            return
        try:
            messages = decode_viser_frame(payload)
        except (ValueError, KeyError, TypeError, zstd_error()):
            return  # not a frame of viser's format
        self.frames.append((arrived, {m["uuid"] for m in messages if m.get("type") == "GuiUpdateMessage"}))

    def first_update(self, uuid: str, after_ms: float) -> float | None:
        """Arrival of the first frame after ``after_ms`` that updates GUI element ``uuid``."""
        return next((at for at, uuids in self.frames if at >= after_ms and uuid in uuids), None)


def _process_tree() -> dict[str, list[int]]:
    """This process, its engine workers and the browser's processes (Linux ``/proc``)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                parent = int(Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(parent, []).append(int(entry))
    groups = {"gui_process": [os.getpid()], "workers": [], "browser": []}
    stack = list(children.get(os.getpid(), []))
    while stack:
        pid = stack.pop()
        stack += children.get(pid, [])
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if b"chrom" in command:
            groups["browser"].append(pid)
        elif b"multiprocessing" in command:
            groups["workers"].append(pid)
    return groups


def cpu_seconds() -> dict[str, float]:
    """CPU time used so far by the GUI process, the workers and the browser."""
    ticks = os.sysconf("SC_CLK_TCK")
    totals = {}
    for group, pids in _process_tree().items():
        total = 0.0
        for pid in pids:
            try:
                fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
                total += (int(fields[11]) + int(fields[12])) / ticks
            except (OSError, IndexError, ValueError):
                pass
        totals[group] = total
    return totals


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def blocked_kr16(engine) -> dict:
    """kr16_cell_pillar with a plate on the +x axis from 0.3 m out: link 1's shoulder has to
    cross it to turn A1 from -1.5 to 1.3, and A1's limits forbid going round: no path."""
    data = engine.scene("kr16_cell_pillar")["scene"]
    data["name"] = BLOCKED
    data["start"], data["goal"] = dict(data["start"], A1=-1.5), dict(data["goal"], A1=1.3)
    data["obstacles"].append({"name": "stop", "shape": "box", "size": [1.7, 0.04, 3.0], "position": [1.15, 0.0, 1.5]})
    return data


def open_page(browser, url: str):
    """A page of the workbench at ``url``, once its panel has loaded."""
    page = browser.new_page(viewport=dict(VIEWPORT))
    page.goto(url)
    page.get_by_role("tab", name="Plan").wait_for(timeout=60_000)
    return page


def click_plan(page) -> None:
    """Show the Plan tab and click its Plan button."""
    page.get_by_role("tab", name="Plan").click()
    page.get_by_role("button", name="Plan", exact=True).click()


def launch_chromium(playwright):
    """Debian's chromium (software WebGL), never a browser download of Playwright's own."""
    return playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)


class Bench:
    def __init__(self, data_dir: Path):
        from workbench.gui.app import WorkbenchGui
        from workbench.server.engine import Engine
        from workbench.server.store import Store

        self.engine = Engine(Store(data_dir), max_concurrent_jobs=1).start()
        if BLOCKED not in [s["id"] for s in self.engine.scenes(limit=10_000)[0]]:
            self.engine.create_scene(blocked_kr16(self.engine))
        self.gui = WorkbenchGui(self.engine, BLOCKED, port=_free_port()).start()
        self.url = f"http://127.0.0.1:{self.gui.port}/"
        self.gui.ready.wait(900)            # the panels open once the kernels are prepared (a first run compiles)
        self.plan_panel = next(p for p in self.gui.panels if p.title == "Plan")
        # the large-tree and click benches measure what 20,000 segments cost a browser: the
        # drawing's budget (growth.EDGE_BUDGET) is lifted here so that they can be drawn
        self.plan_panel.run.edge_budget = 10**9
        deadline = time.monotonic() + 120
        while self.engine.status()["workers_ready"] < 1 and time.monotonic() < deadline:
            time.sleep(0.2)

    def close(self) -> None:
        self.gui.stop()
        self.engine.stop()

    # ------------------------------------------------------------------ set-up per problem
    def open(self, scene: str, task: str | None, planner: str, time_limit: float, options: str = "{}") -> None:
        workspace, panel = self.gui.workspace, self.plan_panel
        if workspace.scene_id != scene:
            workspace.open(scene)
        panel.task.value = f"task {task}" if task else panel.task.options[0]
        panel.planner.value = planner
        panel.bidirectional.value = True
        panel.time_limit.set(time_limit)
        panel.options.set(json.loads(options))

    def headless(self, seed: int) -> dict:
        """The plan job the panel would submit, submitted without any browser connected."""
        panel = self.plan_panel
        panel.seed.set(seed)
        data = panel.problem_data()
        job = self.engine.submit("plan", panel.job_params(data), scene=data)
        self.engine.wait(job["id"], timeout=600)
        return self.engine.result(job["id"])

    def watched(self, page, seed: int) -> dict:
        """Click Plan in the browser and wait until the page shows the whole drawn graph."""
        self.plan_panel.seed.set(seed)
        before = self.engine.jobs(limit=1)
        click_plan(page)
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline:
            jobs = self.engine.jobs(limit=1)
            if jobs and (not before or jobs[0]["id"] != before[0]["id"]):
                break
            time.sleep(0.05)
        job = self.engine.wait(jobs[0]["id"], timeout=600)
        result = self.engine.result(job["id"])
        page.get_by_text(f"plan {job['id'][:8]} ").first.wait_for(timeout=120_000)  # its outcome
        return result


@contextlib.contextmanager
def bench_with_browser():
    """A :class:`Bench` in a temporary data directory and a browser; both closed afterwards."""
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as data_dir, sync_playwright() as playwright:
        browser = launch_chromium(playwright)
        try:
            with contextlib.redirect_stdout(sys.stderr):  # viser's banner
                bench = Bench(Path(data_dir))
            try:
                yield bench, browser
            finally:
                with contextlib.redirect_stdout(sys.stderr):
                    bench.close()
        finally:
            browser.close()


def _rate(result: dict) -> float:
    return result["collision_checks"] / max(result["planning_time_s"], 1e-9)


def throughput(bench: Bench, browser, rounds: int, seeds: list[int]) -> dict:
    """Checks per second, headless and watched, in alternating blocks with the same seeds;
    also the CPU seconds the GUI process, the worker and the browser used per run."""
    rates = {"headless": [], "watched": []}
    per_worker_cpu = {"headless": [], "watched": []}
    cpu = {"headless": [], "watched": []}
    sizes = []

    def record(mode: str, run) -> None:
        before = cpu_seconds()
        result = run()
        used = {k: v - before[k] for k, v in cpu_seconds().items()}
        rates[mode].append(_rate(result))
        per_worker_cpu[mode].append(result["collision_checks"] / max(used["workers"], 1e-3))
        cpu[mode].append(used)
        sizes.append(result["graph_vertices"])

    for _ in range(rounds):
        for seed in seeds:
            record("headless", lambda seed=seed: bench.headless(seed))
        page = open_page(browser, bench.url)
        for seed in seeds:
            record("watched", lambda seed=seed, page=page: bench.watched(page, seed))
        page.close()
    headless, watched = statistics.median(rates["headless"]), statistics.median(rates["watched"])
    cpu_headless, cpu_watched = statistics.median(per_worker_cpu["headless"]), statistics.median(per_worker_cpu["watched"])

    def median_cpu(mode: str) -> dict:
        return {group: round(statistics.median(u[group] for u in cpu[mode]), 2) for group in cpu[mode][0]}

    return {"headless_checks_per_s": round(headless), "watched_checks_per_s": round(watched),
            "drop": round(1.0 - watched / headless, 3),
            "headless_checks_per_worker_cpu_s": round(cpu_headless), "watched_checks_per_worker_cpu_s": round(cpu_watched),
            "drop_per_worker_cpu_s": round(1.0 - cpu_watched / cpu_headless, 3),
            "cpu_s_per_run_headless": median_cpu("headless"), "cpu_s_per_run_watched": median_cpu("watched"),
            "runs_each": len(rates["headless"]), "graph_vertices_median": statistics.median(sizes),
            "all": {k: [round(v) for v in vs] for k, vs in rates.items()}}


def large_tree(bench: Bench, browser, edges: int = 20_000) -> dict:
    """A tree of ``edges`` edges drawn in the browser: unidirectional RDT on the blocked KR16,
    cancelled once the GUI has received that many edges; then how long until the page shows
    the final count (its chunks were sent before it, in order)."""
    bench.open(BLOCKED, None, "rdt-classic", 600.0)
    bench.plan_panel.bidirectional.value = False
    page = open_page(browser, bench.url)
    bench.plan_panel.seed.set(0)
    started = time.monotonic()
    click_plan(page)
    run = bench.plan_panel.run
    while run.drawing is None or run.drawing.edge_count < edges:
        time.sleep(0.1)
    grown = time.monotonic() - started
    job_id = bench.engine.jobs(limit=1)[0]["id"]
    bench.engine.cancel(job_id)
    job = bench.engine.wait(job_id, timeout=600)
    ended = time.monotonic()
    drawing = run.drawing
    page.get_by_text(drawing.describe()).first.wait_for(timeout=120_000)
    shown = time.monotonic() - ended
    page.screenshot(path=str(Path(tempfile.gettempdir()) / "workbench_gui_bench_large_tree.png"))
    page.close()
    return {"job": job["state"], "edges_drawn": drawing.edge_count, "vertices_drawn": drawing.vertex_count,
            "edge_chunks": len(drawing._edge_chunks), "updates_sent": drawing.updates_sent,
            "grown_in_s": round(grown, 1), "shown_after_job_end_s": round(shown, 3)}


def _summary(values: list[float | None]) -> dict:
    valid = sorted(v for v in values if v is not None)
    if not valid:
        return {"timeouts": len(values)}
    return {"median_ms": round(statistics.median(valid), 1), "p90_ms": round(valid[int(0.9 * (len(valid) - 1))], 1),
            "max_ms": round(valid[-1], 1), "timeouts": len(values) - len(valid)}


def click_latency(bench: Bench, browser, clicks: int, time_limit: float, block: int = 5,
                  min_edges: int = 20_000, grow: bool = False) -> dict:
    """A click while a plan runs, timed in the browser, once the live trees have ``min_edges``
    edges; in alternating blocks of ``block`` clicks with the edges drawn and hidden ("Draw
    edges": the software renderer's frame time grows with every line segment). Unless
    ``grow``, the drawing then stops taking the job's growth (the job runs on, with its
    progress in the page), so every click sees a tree of about ``min_edges`` edges; with
    ``grow`` the trees keep growing in the page during the clicks. Per click:

    * ``answer``: from the click to the server's answer (A1's new value) reaching the page's
      websocket (:class:`AnswerClock`);
    * ``shown``: to A1's value changing in the page's DOM;
    * ``painted``: to the end of the frame after that change (the change on screen).
    """
    bench.open(BLOCKED, None, "rdt-connect", time_limit)
    slider = next(p for p in bench.gui.panels if p.title == "Robot").sliders["A1"]
    page = browser.new_page(viewport=dict(VIEWPORT))
    clock = AnswerClock(page)
    page.goto(bench.url)
    page.get_by_role("tab", name="Plan").wait_for(timeout=60_000)
    click_plan(page)
    run = bench.plan_panel.run
    deadline = time.monotonic() + time_limit
    page.wait_for_timeout(1000)
    while (run.drawing is None or run.drawing.edge_count < min_edges) and run.running and time.monotonic() < deadline:
        page.wait_for_timeout(500)
    if not grow and run.drawing is not None:
        run.drawing.add = lambda batch: None  # the drawn tree stays as it is
    # a page busy with seconds-long frames: no wait for navigations after the click
    page.get_by_role("tab", name="Robot").click(no_wait_after=True, timeout=300_000)
    page.get_by_text("Go to goal").first.wait_for(timeout=300_000)
    settings = ("edges_drawn", "edges_hidden")
    figures = {setting: {"answer": [], "shown": [], "painted": []} for setting in settings}
    running, edges = [], []
    for index in range(clicks):
        setting = settings[(index // block) % 2]
        if bench.plan_panel.draw_edges.value != (setting == "edges_drawn"):
            bench.plan_panel.draw_edges.value = setting == "edges_drawn"
            page.wait_for_timeout(1500)
        button = "Go to goal" if index % 2 == 0 else "Go to start"
        running.append(run.running)
        edges.append(run.drawing.edge_count if run.drawing is not None else 0)
        times = page.evaluate(_CLICK_LATENCY_JS, [button, "A1"])
        page.wait_for_timeout(300)  # Playwright reports the frames that arrived meanwhile
        if times is None:
            for values in figures[setting].values():
                values.append(None)
            continue
        clicked, changed, painted = times
        answered = clock.first_update(slider._impl.uuid, clicked)
        figures[setting]["answer"].append(None if answered is None else answered - clicked)
        figures[setting]["shown"].append(changed - clicked)
        figures[setting]["painted"].append(painted - clicked)
    page.close()
    bench.plan_panel.draw_edges.value = True
    job_id = bench.engine.jobs(limit=1)[0]["id"]
    if bench.engine.job(job_id)["state"] == "running":
        bench.engine.cancel(job_id)
    report = {"clicks": clicks, "while_running": sum(running), "growing": grow, "edges_at_clicks": f"{min(edges)}-{max(edges)}",
              "viewport": f"{VIEWPORT['width']}x{VIEWPORT['height']}"}
    for setting in settings:
        report[setting] = {kind: _summary(values) for kind, values in figures[setting].items()}
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m workbench.gui.bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3, help="alternating headless/watched blocks per problem")
    parser.add_argument("--time-limit", type=float, default=2.0, help="seconds per KR16 run (it has no solution)")
    parser.add_argument("--only", choices=["throughput", "large_tree", "click_latency"], action="append",
                        help="run only these parts (repeatable)")
    parser.add_argument("--viewport", default="1400x850", help="browser window WIDTHxHEIGHT (software rendering: "
                        "the frame time, and with it the click latency, grows with the window)")
    parser.add_argument("--clicks", type=int, default=20, help="clicks of the click-latency part (half with "
                        "edges drawn, half hidden, in blocks of five)")
    parser.add_argument("--click-growing", action="store_true", help="click while the drawn trees keep growing "
                        "(default: the drawing stays at 20,000 edges while the job runs on)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.viewport.split("x"))
    VIEWPORT.update(width=width, height=height)
    parts = set(args.only or ["throughput", "large_tree", "click_latency"])
    report = {}
    with bench_with_browser() as (bench, browser):
        if "throughput" in parts:
            bench.open(BLOCKED, None, "rdt-connect", args.time_limit)
            report["kr16_blocked_rdt_connect"] = throughput(bench, browser, args.rounds, [0])
            bench.open(JUSTIN, None, "prm-star", args.time_limit, JUSTIN_OPTIONS)
            report["justin_wall_1.0_prm_star"] = throughput(bench, browser, args.rounds, [0])
        if "large_tree" in parts:
            report["large_tree"] = large_tree(bench, browser)
        if "click_latency" in parts:
            report["click_latency"] = click_latency(bench, browser, args.clicks, 600.0, grow=args.click_growing)
    if args.json:
        json.dump(report, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        for name, figures in report.items():
            print(f"{name}: " + ", ".join(f"{k}={v}" for k, v in figures.items() if k != "all"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Analyse tab: C-space analyses and benchmarks of the open scene as engine jobs, with
progress bars, tables and plots (free ratio per preset, time distribution per planner)."""

from __future__ import annotations

import threading

import plotly.graph_objects as go

from workbench.gui.jobs import JobFollower
from workbench.gui.panels.base import Panel
from workbench.gui.panels.joints import preset_options
from workbench.planning import catalog
from workbench.server.jobs import JobError

ANALYSES = ("free_ratio", "diagonal", "connectivity")


def _figure(title: str) -> go.Figure:
    figure = go.Figure()
    figure.update_layout(title=title, margin={"l": 40, "r": 10, "t": 40, "b": 40}, height=320, showlegend=False)
    return figure


class AnalysisPanel(Panel):
    title = "Analyse"
    icon = "chart-bar"

    def build(self) -> None:
        gui = self.server.gui
        self._followers: list[JobFollower] = []
        self._lock = threading.Lock()
        with gui.add_folder("C-space analysis"):
            self.analysis = gui.add_dropdown("Analysis", list(ANALYSES), initial_value="free_ratio")
            self.samples = gui.add_number("Samples", 20_000, min=1, step=1000)
            gui.add_button("Run analysis (current subset)").on_click(self._on_analyse)
            gui.add_button("Free ratio per preset").on_click(self._on_presets)
            self.analysis_progress = gui.add_progress_bar(0.0)
            self.analysis_table = gui.add_markdown("")
            self.analysis_plot = gui.add_plotly(_figure("free ratio per preset"), aspect=1.3, visible=False)
        with gui.add_folder("Benchmark"):
            self.bench_planners = {name: gui.add_checkbox(f"bench {name}", name == "rdt-connect")
                                   for name in catalog.planner_names()}
            self.runs = gui.add_number("Runs per planner", 5, min=1, step=1)
            self.bench_time = gui.add_number("Time limit per run (s)", 2.0, step=0.5)
            gui.add_button("Run benchmark").on_click(self._on_bench)
            self.bench_progress = gui.add_progress_bar(0.0)
            self.bench_table = gui.add_markdown("")
            self.bench_plot = gui.add_plotly(_figure("planning time per planner"), aspect=1.3, visible=False)
        self.add_status()

    def close(self) -> None:
        for follower in self._followers:
            follower.stop()

    def _submit(self, kind: str, params: dict, event, on_end, progress) -> str | None:
        try:
            job = self.engine.submit(kind, params, scene=self.workspace.problem_data())
        except (JobError, ValueError) as error:
            self.report(str(error), error=True, event=event)
            return None

        def on_events(events: list[dict]) -> None:
            for item in events:
                fraction = (item.get("data") or {}).get("fraction") if item["type"] == "progress" else None
                if fraction is not None:
                    progress(fraction)

        self._followers.append(JobFollower(self.engine, job["id"], on_events, on_end))
        return job["id"]

    def _run(self, kind: str, params: dict, event, bar, what: str, show) -> None:
        """Submit a job whose progress fills ``bar`` and whose result ``show(result)`` displays."""
        bar.value = 0.0

        def on_end(job: dict) -> None:
            bar.value = 100.0
            if job["state"] != "succeeded":
                self.report(f"{what} {job['state']}: {job.get('error') or ''}", error=True)
                return
            show(self.engine.result(job["id"]))
            self.report(f"{what} done")

        if self._submit(kind, params, event, on_end, lambda fraction: setattr(bar, "value", 100.0 * fraction)):
            self.report(f"{what} running")

    # ------------------------------------------------------------------ analyses
    def _on_analyse(self, event) -> None:
        analysis = self.analysis.value
        params = {"analysis": analysis, "active_joints": list(self.workspace.active)}
        if analysis != "diagonal":
            params["samples"] = int(self.samples.value)

        def show(result: dict) -> None:
            self.analysis_table.content = self._analysis_table(result)

        self._run("analyse", params, event, self.analysis_progress, analysis, show)

    @staticmethod
    def _analysis_table(result: dict) -> str:
        kind = result["analysis"]
        if kind == "free_ratio":
            return ("| joints | samples | free | ratio | 95 % interval |\n|---|---|---|---|---|\n"
                    f"| {result['dof']} | {result['samples']} | {result['free']} | {result['ratio']:.3%} | "
                    f"{result['ci_low']:.3%} – {result['ci_high']:.3%} |")
        if kind == "diagonal":
            rows = "\n".join(f"| {name} | {span:.1f} |" for name, span in
                             sorted(result["spans"].items(), key=lambda item: -item[1])[:12])
            return (f"diagonal **{result['diagonal']:.1f}** units ({result['diagonal_m']:.2f} m), "
                    f"{result['checks_to_cross']} checks to cross it\n\n| joint | span |\n|---|---|\n{rows}")
        return (f"| samples | free | roadmap vertices | components | discarded |\n|---|---|---|---|---|\n"
                f"| {result['samples']} | {result['free_samples']} | {result['roadmap_vertices']} | "
                f"{result['components']} | {result['discarded_share']:.1%} |")

    def _on_presets(self, event) -> None:
        robot = self.workspace.world.robot
        presets = list(robot.presets) or preset_options(robot)
        results: dict[str, dict] = {}
        fractions = {name: 0.0 for name in presets}

        def progress_of(name: str):
            def progress(fraction: float) -> None:
                fractions[name] = fraction
                self.analysis_progress.value = 100.0 * sum(fractions.values()) / len(fractions)
            return progress

        def end_of(name: str):
            def on_end(job: dict) -> None:
                with self._lock:
                    fractions[name] = 1.0
                    results[name] = self.engine.result(job["id"]) if job["state"] == "succeeded" else {}
                    if len(results) == len(presets):
                        self._show_presets(presets, results)
            return on_end

        for name in presets:
            params = {"analysis": "free_ratio", "active_joints": name, "samples": int(self.samples.value)}
            if self._submit("analyse", params, event, end_of(name), progress_of(name)) is None:
                return
        self.report(f"free ratio of {len(presets)} presets running")

    def _show_presets(self, presets: list[str], results: dict[str, dict]) -> None:
        rows = "\n".join(f"| {name} | {r.get('dof', '–')} | {r['ratio']:.3%} |" if r else f"| {name} | – | failed |"
                         for name, r in ((n, results[n]) for n in presets))
        self.analysis_table.content = f"| preset | joints | free ratio |\n|---|---|---|\n{rows}"
        figure = _figure("free ratio per preset")
        figure.add_bar(x=presets, y=[100.0 * results[n].get("ratio", 0.0) for n in presets])
        figure.update_yaxes(title="free (%)")
        self.analysis_plot.figure = figure
        self.analysis_plot.visible = True
        self.analysis_progress.value = 100.0
        self.report("free ratio per preset done")

    # ------------------------------------------------------------------ benchmarks
    def _on_bench(self, event) -> None:
        planners = [name for name, box in self.bench_planners.items() if box.value]
        if not planners:
            self.report("benchmark: tick at least one planner", error=True, event=event)
            return
        params = {"planners": planners, "runs": int(self.runs.value), "time_limit": float(self.bench_time.value)}
        self._run("bench", params, event, self.bench_progress, f"benchmark of {', '.join(planners)}", self._show_bench)

    def _show_bench(self, report: dict) -> None:
        lines = ["| planner | solved | median time (s) | mean length | median checks |", "|---|---|---|---|---|"]
        for summary in report["summaries"]:
            time_s, length, checks = summary["time_s"], summary["path_length"], summary["collision_checks"]
            lines.append(f"| {summary['planner']} | {summary['successes']}/{summary['runs']} | "
                         f"{time_s.get('median') or 0:.3f} | {length.get('mean') or 0:.1f} | "
                         f"{checks.get('median') or 0:.0f} |")
        self.bench_table.content = "\n".join(lines)
        figure = _figure("planning time per planner")
        for planner in dict.fromkeys(run["planner"] for run in report["runs"]):
            figure.add_box(y=[run["time_s"] for run in report["runs"] if run["planner"] == planner], name=planner)
        figure.update_yaxes(title="time (s)")
        self.bench_plot.figure = figure
        self.bench_plot.visible = True

"""Analyse tab: C-space analyses and benchmarks of the open scene as engine jobs, with
progress bars, tables and plots (free ratio per preset, time distribution per planner). A job's
place in the queue is shown while it waits; results of a scene no longer open are not shown."""

from __future__ import annotations

import threading

import plotly.graph_objects as go

from workbench.gui.fields import Field, Invalid, Number, checked
from workbench.gui.jobs import JobFollower
from workbench.gui.panels.base import Panel
from workbench.gui.panels.joints import preset_options
from workbench.gui.plan_runs import time_limit_rule
from workbench.gui.wording import job_news, length_unit, stopped
from workbench.planning import catalog
from workbench.server.jobs import JobError

ANALYSES = ("free_ratio", "diagonal", "connectivity")
DEFAULT_SAMPLES, MAX_SAMPLES = 20_000, 10_000_000          # the analyse job's bound
DEFAULT_RUNS, MAX_RUNS, DEFAULT_RUN_S = 5, 1000, 2.0       # the bench job's bound on runs per planner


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
            self.samples = Field(gui, "Samples", DEFAULT_SAMPLES, Number(integer=True, minimum=1, maximum=MAX_SAMPLES))
            gui.add_button("Run analysis (current subset)").on_click(self._on_analyse)
            gui.add_button("Free ratio per preset").on_click(self._on_presets)
            self.analysis_progress = gui.add_progress_bar(0.0)
            self.analysis_table = gui.add_markdown("")
            self.analysis_plot = gui.add_plotly(_figure("free ratio per preset"), aspect=1.3, visible=False)
        with gui.add_folder("Benchmark"):
            self.bench_planners = {name: gui.add_checkbox(f"bench {name}", name == "rdt-connect")
                                   for name in catalog.planner_names()}
            self.runs = Field(gui, "Runs per planner", DEFAULT_RUNS, Number(integer=True, minimum=1, maximum=MAX_RUNS))
            self.bench_time = Field(gui, "Time limit per run (s)", DEFAULT_RUN_S, time_limit_rule(self.engine))
            gui.add_button("Run benchmark").on_click(self._on_bench)
            self.bench_progress = gui.add_progress_bar(0.0)
            self.bench_table = gui.add_markdown("")
            self.bench_plot = gui.add_plotly(_figure("planning time per planner"), aspect=1.3, visible=False)
        self.add_status()
        self.workspace.on("opened", self._on_opened)

    def close(self) -> None:
        for follower in self._followers:
            follower.stop()

    def _on_opened(self) -> None:
        """Another scene: the tables, plots and bars of the last one go, the inputs start anew."""
        self.analysis_table.content = self.bench_table.content = ""
        self.analysis_plot.visible = self.bench_plot.visible = False
        self.analysis_progress.value = self.bench_progress.value = 0.0
        self.samples.set(DEFAULT_SAMPLES)
        self.runs.set(DEFAULT_RUNS)
        self.bench_time.set(DEFAULT_RUN_S)

    def _submit(self, kind: str, params: dict, event, what: str, on_end, progress) -> str | None:
        """Submit a job on the open scene; its waiting and start are reported as ``what``, its end
        goes to ``on_end(job)`` only while its scene is still the open one."""
        workspace = self.workspace
        opening, scene_id = workspace.openings, workspace.scene_id
        try:
            job = self.engine.submit(kind, params, scene=workspace.problem_data())
        except (JobError, ValueError) as error:
            self.report(str(error), error=True, event=event)
            return None

        def on_events(events: list[dict]) -> None:
            if workspace.openings != opening:
                return
            news = job_news(events)
            if news is not None:
                self.report(f"{what}: job {job['id'][:8]} {news}")
            for item in events:
                fraction = (item.get("data") or {}).get("fraction") if item["type"] == "progress" else None
                if fraction is not None:
                    progress(fraction)

        def ended(record: dict) -> None:
            if workspace.openings != opening:
                self.report(f"{what} {record['id'][:8]} of scene {scene_id} {record['state']}; not shown: "
                            f"scene {workspace.scene_id} is open now")
                return
            on_end(record)

        self._followers.append(JobFollower(self.engine, job["id"], on_events, ended))
        return job["id"]

    def _run(self, kind: str, params: dict, event, bar, what: str, show) -> None:
        """Submit a job whose progress fills ``bar`` and whose result ``show(result)`` displays."""
        bar.value = 0.0

        def on_end(job: dict) -> None:
            if job["state"] != "succeeded":
                bar.value = 0.0  # a full bar would say it was done
                self.report(stopped(what, job), error=job["state"] == "failed")
                return
            bar.value = 100.0
            show(self.engine.result(job["id"]))
            self.report(f"{what} done")

        job_id = self._submit(kind, params, event, what, on_end, lambda fraction: setattr(bar, "value", 100.0 * fraction))
        if job_id is not None:
            self.report(f"{what}: job {job_id[:8]} queued")

    # ------------------------------------------------------------------ analyses
    def _on_analyse(self, event) -> None:
        analysis = self.analysis.value
        params = {"analysis": analysis, "active_joints": list(self.workspace.active)}
        if analysis != "diagonal":
            try:
                params["samples"] = self.samples.checked()
            except Invalid as error:
                self.report(f"not run: {error}", error=True, event=event)
                return

        def show(result: dict) -> None:
            self.analysis_table.content = self._analysis_table(result)

        self._run("analyse", params, event, self.analysis_progress, analysis, show)

    def _analysis_table(self, result: dict) -> str:
        kind = result["analysis"]
        if kind == "free_ratio":
            return ("| joints | samples | free | ratio | 95 % interval |\n|---|---|---|---|---|\n"
                    f"| {result['dof']} | {result['samples']} | {result['free']} | {result['ratio']:.3%} | "
                    f"{result['ci_low']:.3%} – {result['ci_high']:.3%} |")
        if kind == "diagonal":
            rows = "\n".join(f"| {name} | {span:.1f} |" for name, span in
                             sorted(result["spans"].items(), key=lambda item: -item[1])[:12])
            unit = length_unit(self.workspace.world.robot.metric_unit)
            return (f"diagonal **{result['diagonal']:.1f}** {unit} ({result['diagonal_m']:.2f} m), "
                    f"{result['checks_to_cross']:,} checks to cross it\n\n| joint | span ({unit}) |\n|---|---|\n{rows}")
        return (f"| samples | free | roadmap vertices | components | discarded |\n|---|---|---|---|---|\n"
                f"| {result['samples']} | {result['free_samples']} | {result['roadmap_vertices']} | "
                f"{result['components']} | {result['discarded_share']:.1%} |")

    def _on_presets(self, event) -> None:
        try:
            samples = self.samples.checked()
        except Invalid as error:
            self.report(f"not run: {error}", error=True, event=event)
            return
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
            params = {"analysis": "free_ratio", "active_joints": name, "samples": samples}
            if self._submit("analyse", params, event, f"free ratio of {name}", end_of(name), progress_of(name)) is None:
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
        try:
            runs, time_limit = checked(self.runs, self.bench_time)
        except Invalid as error:
            self.report(f"not run: {error}", error=True, event=event)
            return
        params = {"planners": planners, "runs": runs, "time_limit": float(time_limit)}
        self._run("bench", params, event, self.bench_progress, f"benchmark of {', '.join(planners)}", self._show_bench)

    def _show_bench(self, report: dict) -> None:
        unit = length_unit(self.workspace.world.robot.metric_unit)
        lines = [f"| planner | solved | median time (s) | mean length ({unit}) | median checks |", "|---|---|---|---|---|"]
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

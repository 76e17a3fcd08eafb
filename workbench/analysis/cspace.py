"""C-space analysis (docs/algorithms.md#c-space-analysis): the diagonal, the free ratio with a
confidence interval, and the connectivity of ``C_free`` read off a visibility roadmap.

All three work on a :class:`workbench.scenes.world.World` and a joint subset (a group name, joint
names or configuration indices; default: the scene's active joints). Inactive joints keep the
values of a base configuration (default: the scene's start, else the robot's home), as
planning does (docs/algorithms.md#task-oriented-planning). Each report has ``to_dict()``
(JSON-ready) and ``format_table()``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import norm

from workbench.collision.checker import CollisionChecker
from workbench.planning.planners import GrowthBatch, make_planner
from workbench.planning.problem import Termination
from workbench.planning.union_find import UnionFind
from workbench.scenes.world import World


# ---------------------------------------------------------------------- helpers
def active_indices(world: World, active=None) -> np.ndarray:
    """Configuration indices of ``active``: a group name, joint names, indices or ``None``
    (the scene's active joints, else the robot's default group)."""
    if isinstance(active, np.ndarray) or (isinstance(active, (list, tuple)) and active
                                          and all(isinstance(a, (int, np.integer)) for a in active)):
        indices = np.asarray(active, dtype=np.int64).reshape(-1)
        if indices.size and (indices.min() < 0 or indices.max() >= world.robot.dof):
            raise ValueError(f"joint indices must lie in 0..{world.robot.dof - 1}")
        return indices
    return world.active_indices(list(active) if isinstance(active, tuple) else active)


def base_configuration(world: World, base=None) -> np.ndarray:
    """The configuration inactive joints are copied from: ``base``, the scene's start, or home."""
    if base is not None:
        return np.array(base, dtype=float).reshape(world.robot.dof)
    if world.scene.start is not None:
        return world.configuration(world.scene.start, "start")
    return world.robot.home()


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion.

    E. B. Wilson, "Probable inference, the law of succession, and statistical inference",
    J. Amer. Statist. Assoc. 22 (1927) 209-212; recommended over the Wald interval
    p ± z·sqrt(p(1-p)/n) by Brown, Cai and DasGupta, "Interval estimation for a binomial
    proportion", Statist. Sci. 16 (2001) 101-133, eq. (4). With p = successes/trials and z the
    two-sided normal quantile::

        centre = (p + z²/2n) / (1 + z²/n)
        half   = z / (1 + z²/n) · sqrt(p(1-p)/n + z²/4n²)

    Unlike the Wald interval it stays inside [0, 1] and is not empty at p = 0 or 1.
    """
    if trials <= 0:
        return 0.0, 1.0
    if not 0 <= successes <= trials:
        raise ValueError(f"successes must lie in 0..{trials}, got {successes}")
    z = float(norm.ppf(0.5 + confidence / 2))
    p = successes / trials
    denominator = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials))
    return max(0.0, centre - half), min(1.0, centre + half)


def _joint_names(world: World, indices: np.ndarray) -> list[str]:
    return [world.robot.joint_names[i] for i in indices]


# ---------------------------------------------------------------------- diagonal
@dataclass
class DiagonalReport:
    """The weighted L1 length of C's diagonal over the active joints and what it costs to
    check a straight line across it."""

    robot: str
    active_joints: list[str]
    diagonal: float            # metric units
    metric_unit: float         # metres per unit
    resolution: float          # metric units
    checks_to_cross: int
    spans: dict[str, float]    # each joint's share of the diagonal, metric units

    @property
    def dof(self) -> int:
        return len(self.active_joints)

    def to_dict(self) -> dict:
        return {"robot": self.robot, "dof": self.dof, "active_joints": self.active_joints,
                "diagonal": self.diagonal, "diagonal_m": self.diagonal * self.metric_unit,
                "metric_unit_m": self.metric_unit, "resolution": self.resolution,
                "checks_to_cross": self.checks_to_cross, "spans": self.spans}

    def format_table(self) -> str:
        lines = [(f"{self.robot}, {self.dof} active joints: diagonal {self.diagonal:,.1f} units "
                  f"({self.diagonal * self.metric_unit:,.2f} m), {self.checks_to_cross:,} checks to cross it "
                  f"at resolution {self.resolution:g}"),
                 f"  {'joint':<22} {'span (units)':>12} {'share':>7}"]
        for name, span in sorted(self.spans.items(), key=lambda item: -item[1]):
            share = span / self.diagonal if self.diagonal else 0.0
            lines.append(f"  {name:<22} {span:12,.1f} {share:7.1%}")
        return "\n".join(lines)


def diagonal_report(world: World, active=None) -> DiagonalReport:
    """Diagonal of C over ``active`` (docs/algorithms.md#metric) and the checks needed to cross it."""
    indices = active_indices(world, active)
    space = world.space
    spans = (space.upper - space.lower) * space.unit_weights
    return DiagonalReport(
        robot=world.robot.name, active_joints=_joint_names(world, indices),
        diagonal=space.diagonal(indices), metric_unit=space.metric_unit, resolution=space.resolution,
        checks_to_cross=space.checks_to_cross_diagonal(indices),
        spans={world.robot.joint_names[i]: float(spans[i]) for i in indices})


# ---------------------------------------------------------------------- free ratio
@dataclass
class FreeRatioReport:
    """Share of uniform samples over the active joints that are collision-free, with a Wilson
    score interval."""

    robot: str
    active_joints: list[str]
    samples: int
    free: int
    confidence: float
    ci_low: float
    ci_high: float
    seed: int
    obstacles: int             # obstacles in the checked world (0: self-collision only)
    seconds: float

    @property
    def dof(self) -> int:
        return len(self.active_joints)

    @property
    def ratio(self) -> float:
        return self.free / self.samples if self.samples else 0.0

    def to_dict(self) -> dict:
        return {"robot": self.robot, "dof": self.dof, "active_joints": self.active_joints,
                "samples": self.samples, "free": self.free, "ratio": self.ratio,
                "confidence": self.confidence, "ci_low": self.ci_low, "ci_high": self.ci_high,
                "interval": "Wilson score", "seed": self.seed, "obstacles": self.obstacles,
                "seconds": self.seconds}

    def format_table(self) -> str:
        return (f"{self.robot}, {self.dof} active joints, {self.obstacles} obstacles: C_free ratio "
                f"{self.ratio:.3%} ({self.free:,}/{self.samples:,}; {self.confidence:.0%} CI "
                f"{self.ci_low:.3%}..{self.ci_high:.3%}, Wilson), seed {self.seed}, {self.seconds:.2f} s")


def free_ratio(world: World, active=None, samples: int = 100_000, seed: int = 0, base=None,
               with_obstacles: bool = True, confidence: float = 0.95, batch: int = 20_000,
               progress=None) -> FreeRatioReport:
    """Estimate |C_free| / |C| over the active joints from ``samples`` uniform samples.

    ``with_obstacles=False`` checks self-collision only (the "free space without obstacles"
    of the study's Table 4.2). Reproducible: the same seed gives the same samples.
    ``progress(done)`` hears of the samples checked after every batch.
    """
    if samples <= 0:
        raise ValueError("samples must be positive")
    indices = active_indices(world, active)
    q0 = base_configuration(world, base)
    checker = world.checker if with_obstacles else CollisionChecker(
        world.robot, [], padding=world.checker.padding, base_pose=world.base_pose)
    lower, upper = world.space.lower[indices], world.space.upper[indices]
    rng = np.random.default_rng(seed)
    started = time.perf_counter()
    free = 0
    for offset in range(0, samples, batch):
        n = min(batch, samples - offset)
        Q = np.repeat(q0[None, :], n, axis=0)
        Q[:, indices] = lower + rng.random((n, len(indices))) * (upper - lower)
        free += int(np.count_nonzero(checker.is_valid_batch(Q)))
        if progress is not None:
            progress(offset + n)
    low, high = wilson_interval(free, samples, confidence)
    return FreeRatioReport(
        robot=world.robot.name, active_joints=_joint_names(world, indices), samples=samples, free=free,
        confidence=confidence, ci_low=low, ci_high=high, seed=seed, obstacles=len(checker.obstacles()),
        seconds=time.perf_counter() - started)


# ---------------------------------------------------------------------- connectivity
@dataclass
class ComponentLife:
    """One roadmap component: founded by a guard, ended when a connector merged it into an
    older component (``merged_at`` None: still alive at the end)."""

    born_at: int               # samples drawn when its guard was added
    merged_at: int | None = None
    guards: int = 1            # guards it held (its own plus those merged into it)

    def lifetime(self, end: int) -> int:
        return (self.merged_at if self.merged_at is not None else end) - self.born_at


class GrowthLog:
    """A growth observer that keeps every batch of a roadmap's growth (see
    :class:`workbench.planning.planners.base.GrowthBatch`)."""

    def __init__(self):
        self.ids: list[np.ndarray] = []
        self.samples_at: list[np.ndarray] = []
        self.edges: list[np.ndarray] = []

    def __call__(self, batch: GrowthBatch) -> None:
        self.ids.append(batch.first_vertex + np.arange(len(batch.vertices)))
        self.samples_at.append(batch.samples_at)
        self.edges.append(batch.edges)


def component_history(log: GrowthLog) -> tuple[list[ComponentLife], list[tuple[int, int, int]], int]:
    """Replay a visibility roadmap's growth: a vertex without edges to older vertices is a
    guard and founds a component; a connector merges the components of the guards it links
    into the oldest of them. Returns the component lives, the curve (samples drawn, roadmap
    vertices, components) after every kept vertex, and the number of guards."""
    ids = np.concatenate(log.ids) if log.ids else np.empty(0, dtype=np.int64)
    samples_at = np.concatenate(log.samples_at) if log.samples_at else np.empty(0, dtype=np.int64)
    edges = np.concatenate(log.edges).reshape(-1, 2) if log.edges else np.empty((0, 2), dtype=np.int64)
    older: dict[int, list[int]] = {}
    for a, b in edges.tolist():
        older.setdefault(max(a, b), []).append(min(a, b))
    sets, oldest = UnionFind(), []
    label_of: dict[int, int] = {}
    lives: list[ComponentLife] = []
    curve: list[tuple[int, int, int]] = []
    for count, (vertex, samples) in enumerate(zip(ids.tolist(), samples_at.tolist()), start=1):
        linked = older.get(vertex)
        if not linked:
            label = sets.add()
            oldest.append(label)
            lives.append(ComponentLife(born_at=samples))
        else:
            labels = sorted({oldest[sets.find(label_of[u])] for u in linked})
            label = labels[0]
            for other in labels[1:]:
                lives[other].merged_at = samples
                lives[label].guards += lives[other].guards
                oldest[sets.union(label, other)] = label
        label_of[vertex] = label
        curve.append((samples, count, sets.components))
    return lives, curve, len(lives)


@dataclass
class ConnectivityReport:
    """Growth of a PRM-visibility roadmap over the active joints, and its reading
    (docs/algorithms.md#c-space-analysis)."""

    robot: str
    active_joints: list[str]
    samples: int               # samples drawn (free or not)
    free_samples: int
    guards: int
    connectors: int
    discarded: int             # free samples that saw exactly one component
    components: int            # at the end
    seed: int
    seconds: float
    curve: list[tuple[int, int, int]]        # (samples, roadmap vertices, components)
    lives: list[ComponentLife] = field(default_factory=list)
    findings: list[str] = field(default_factory=list)

    @property
    def roadmap_vertices(self) -> int:
        return self.guards + self.connectors

    @property
    def discarded_share(self) -> float:
        return self.discarded / self.free_samples if self.free_samples else 0.0

    def lifetime_summary(self) -> dict:
        """Lifetimes (samples) of components that were merged, and of those alive at the end."""
        merged = [life.lifetime(self.samples) for life in self.lives if life.merged_at is not None]
        alive = [life for life in self.lives if life.merged_at is None]
        return {
            "components_created": len(self.lives),
            "merged": len(merged),
            "merged_lifetime_median": float(np.median(merged)) if merged else None,
            "merged_lifetime_max": int(max(merged)) if merged else None,
            "alive": len(alive),
            "alive_guards": sorted((life.guards for life in alive), reverse=True),
            "alive_lifetime_min": int(min(life.lifetime(self.samples) for life in alive)) if alive else None,
        }

    def to_dict(self) -> dict:
        return {"robot": self.robot, "dof": len(self.active_joints), "active_joints": self.active_joints,
                "samples": self.samples, "free_samples": self.free_samples, "guards": self.guards,
                "connectors": self.connectors, "roadmap_vertices": self.roadmap_vertices,
                "discarded": self.discarded, "discarded_share": self.discarded_share,
                "components": self.components, "seed": self.seed, "seconds": self.seconds,
                "curve": [{"samples": s, "roadmap_vertices": v, "components": c} for s, v, c in self.curve],
                "lifetimes": self.lifetime_summary(), "findings": self.findings}

    def format_table(self, rows: int = 10) -> str:
        lines = [(f"{self.robot}, {len(self.active_joints)} active joints: PRM-visibility over {self.samples:,} "
                  f"samples ({self.free_samples:,} free) in {self.seconds:.1f} s"),
                 (f"  roadmap {self.roadmap_vertices:,} vertices ({self.guards:,} guards, {self.connectors:,} "
                  f"connectors), {self.components:,} components; {self.discarded_share:.1%} of free samples discarded"),
                 f"  {'samples':>8} {'vertices':>9} {'components':>11}"]
        for s, v, c in _thin(self.curve, rows):
            lines.append(f"  {s:8,d} {v:9,d} {c:11,d}")
        summary = self.lifetime_summary()
        if summary["merged"]:
            lines.append(f"  {summary['merged']} of {summary['components_created']} components merged, median lifetime "
                         f"{summary['merged_lifetime_median']:.0f} samples (longest {summary['merged_lifetime_max']})")
        lines += [f"  - {finding}" for finding in self.findings]
        return "\n".join(lines)


def _thin(curve: list, rows: int) -> list:
    """At most ``rows`` points of the curve at roughly even sample counts, the last included."""
    if len(curve) <= rows:
        return list(curve)
    picks = np.unique(np.linspace(0, len(curve) - 1, rows).round().astype(int))
    return [curve[i] for i in picks]


def interpret(report: ConnectivityReport) -> list[str]:
    """The plain-language reading (docs/algorithms.md#c-space-analysis), from the roadmap's history.

    * components merge fast -> well-connected
    * several large components persist -> narrow passages
    * components never merge -> disconnected (as far as this many samples can tell)
    * many short-lived small components -> ragged boundary of C_free
    """
    end = report.samples
    findings = []
    if report.guards == 0:
        return ["no free sample: C_free is empty or too small to hit with this many samples"]
    lives = report.lives
    alive = [life for life in lives if life.merged_at is None]
    merged = [life for life in lives if life.merged_at is not None]
    quick = 0.1 * end
    if len(alive) == 1:
        median = float(np.median([life.lifetime(end) for life in merged])) if merged else 0.0
        if median <= quick:
            findings.append(f"well-connected: every component merged into one, typically within {median:.0f} samples")
        else:
            findings.append(f"connected in the end, but merges were slow (median {median:.0f} samples): "
                            "passages between regions are narrow")
    else:
        large = [life for life in alive if life.guards >= 2]
        last_merge = max((life.merged_at for life in merged), default=0)
        if last_merge < 0.5 * end:
            findings.append(f"{len(alive)} components never merged during the last half of the run: C_free looks "
                            "disconnected (or its passages are too narrow for this many samples)")
        elif len(large) >= 2:
            findings.append(f"{len(large)} large components persist and merges still happen: narrow passages")
        else:
            findings.append(f"{len(alive)} components remain, still merging: keep sampling to tell narrow passages "
                            "from disconnection")
    # ragged: lone guards keep appearing late in the run and are joined almost at once
    short_lived = [life for life in merged if life.guards == 1 and life.lifetime(end) <= 0.05 * end]
    late = [life for life in short_lived if life.born_at > 0.5 * end]
    if len(short_lived) >= 10 and len(short_lived) >= 0.5 * len(lives) and len(late) >= 3:
        findings.append(f"many short-lived small components ({len(short_lived)} of {len(lives)} merged within "
                        f"{0.05 * end:.0f} samples, {len(late)} of them born in the second half): the boundary of "
                        "C_free is ragged")
    if report.discarded_share >= 0.9:
        findings.append(f"{report.discarded_share:.0%} of free samples saw exactly one component: the guards cover "
                        "C_free well")
    return findings


def connectivity_report(world: World, active=None, samples: int = 1000, seed: int = 0, base=None,
                        time_limit: float = 60.0, progress=None) -> ConnectivityReport:
    """Grow a PRM-visibility roadmap (Nissoux, Siméon, Laumond 1999) over the active joints
    for ``samples`` samples (or ``time_limit`` seconds) and report how it grew;
    ``progress(samples_drawn)`` hears of every batch of growth."""
    indices = active_indices(world, active)
    log = GrowthLog()

    def observe(batch: GrowthBatch) -> None:
        log(batch)
        if progress is not None:
            progress(int(batch.counters["samples"]))

    planner = make_planner("prm-visibility", world.space, world.checker, options={"max_samples": samples},
                           observer=observe)
    started = time.perf_counter()
    planner.construct(Termination.time(time_limit), indices, base_configuration(world, base), seed)
    lives, curve, guards = component_history(log)
    connectors = len(planner.roadmap) - guards
    report = ConnectivityReport(
        robot=world.robot.name, active_joints=_joint_names(world, indices), samples=planner.samples_drawn,
        free_samples=len(planner.roadmap) + planner.discarded_samples, guards=guards, connectors=connectors,
        discarded=planner.discarded_samples, components=planner.roadmap.components, seed=seed,
        seconds=time.perf_counter() - started,
        curve=curve + [(planner.samples_drawn, len(planner.roadmap), planner.roadmap.components)],
        lives=lives)
    report.findings = interpret(report)
    return report

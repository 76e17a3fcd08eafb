"""Samplers of configurations, batched and restricted to the active joints.

Every sampler draws ``sample(n) -> (n, dof)`` configurations whose active joints vary inside
the joint limits and whose other joints are copied from ``base`` (the configuration planning
starts from), as the study's variable degrees of freedom require.

Each is declared once in :mod:`workbench.planning.catalog` (its name and parameters), and
:func:`make_sampler` builds it by name. Base samplers: :class:`UniformSampler` (seeded),
:class:`HaltonSampler` (deterministic, Halton 1960), :class:`GridSampler`,
:class:`DispersionSampler` (farthest point). Narrow-passage filters wrap any base sampler and
may return fewer than ``n`` rows when candidates are scarce (planners simply ask again): :class:`BridgeSampler` (Hsu et al. 2003),
:class:`NearObstacleSampler` (Gaussian sampling, Boor, Overmars, van der Stappen 1999) and
:class:`FarFromObstacleSampler`.
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod

import numpy as np
from scipy.stats import qmc

from workbench.planning import catalog
from workbench.planning.catalog import SamplerChoice
from workbench.planning.space import ConfigurationSpace


class GridTooLargeError(ValueError):
    """A grid with more points than allowed (per_axis ** dims grows explosively)."""


def _active(space: ConfigurationSpace, active_joints) -> np.ndarray:
    return np.arange(space.dof) if active_joints is None else np.asarray(active_joints, dtype=np.int64).reshape(-1)


def _base(space: ConfigurationSpace, base) -> np.ndarray:
    return space.robot.home() if base is None else np.array(base, dtype=float).reshape(space.dof)


def _embed(space, active, base, unit: np.ndarray) -> np.ndarray:
    """Points of the unit cube over the active joints -> full configurations."""
    Q = np.repeat(base[None, :], len(unit), axis=0)
    Q[:, active] = space.lower[active] + unit * (space.upper[active] - space.lower[active])
    return Q


class UniformSampler:
    """Uniform random configurations (numpy ``Generator``, reproducible with ``seed``)."""

    def __init__(self, space: ConfigurationSpace, active_joints=None, base=None, seed: int = 0):
        self.space = space
        self.active_joints = _active(space, active_joints)
        self.base = _base(space, base)
        self.rng = np.random.default_rng(seed)

    def sample(self, n: int) -> np.ndarray:
        return _embed(self.space, self.active_joints, self.base, self.rng.random((n, len(self.active_joints))))


class HaltonSampler:
    """The Halton sequence over the active joints (Halton 1960): deterministic, so identical
    inputs give identical plans.

    ``scramble`` applies scipy's seeded Owen-type scrambling (still deterministic for a fixed
    ``seed``); ``skip`` drops the first elements of the sequence (the unscrambled sequence
    starts at the lower corner).
    """

    def __init__(self, space: ConfigurationSpace, active_joints=None, base=None, seed: int = 0,
                 scramble: bool = False, skip: int = 1):
        self.space = space
        self.active_joints = _active(space, active_joints)
        self.base = _base(space, base)
        self._engine = qmc.Halton(d=len(self.active_joints), scramble=scramble, seed=seed)
        if skip:
            self._engine.fast_forward(skip)

    def sample(self, n: int) -> np.ndarray:
        return _embed(self.space, self.active_joints, self.base, self._engine.random(n))


class GridSampler:
    """The points of a regular grid (cell centres, ``per_axis`` per active joint), in order or
    shuffled with ``seed``; after the last point it starts over.

    The grid has ``per_axis ** dims`` points (2 per axis in 15 D: 32768; 3 per axis:
    14,348,907): above ``warn_above`` points a warning is issued, above ``max_samples`` a
    :class:`GridTooLargeError`.
    """

    def __init__(self, space: ConfigurationSpace, per_axis: int, active_joints=None, base=None,
                 shuffle: bool = False, seed: int = 0, max_samples: int = 10**6, warn_above: int = 10**4):
        self.space = space
        self.active_joints = _active(space, active_joints)
        self.base = _base(space, base)
        dims = len(self.active_joints)
        self.per_axis = int(per_axis)
        if self.per_axis < 1:
            raise ValueError(f"per_axis must be at least 1, got {per_axis}")
        total = self.per_axis ** dims
        if total > max_samples:
            raise GridTooLargeError(
                f"a grid of {self.per_axis} per axis over {dims} joints has {self.per_axis}**{dims} = {total:,} "
                f"points, more than max_samples = {max_samples:,}")
        if total > warn_above:
            warnings.warn(f"grid sampler: {self.per_axis}**{dims} = {total:,} points", stacklevel=2)
        self.size = total
        self._order = np.random.default_rng(seed).permutation(total) if shuffle else None
        self._next = 0

    def __len__(self) -> int:
        return self.size

    def sample(self, n: int) -> np.ndarray:
        index = (self._next + np.arange(n)) % self.size
        self._next = (self._next + n) % self.size
        if self._order is not None:
            index = self._order[index]
        dims = len(self.active_joints)
        digits = (index[:, None] // self.per_axis ** np.arange(dims)[None, :]) % self.per_axis
        return _embed(self.space, self.active_joints, self.base, (digits + 0.5) / self.per_axis)


class DispersionSampler:
    """Farthest-point samples: each new sample is the candidate, from a pool drawn by ``source``
    (uniform by default), farthest under the space metric from all samples so far (greedy
    minimal-dispersion sampling, LaValle, *Planning Algorithms* §5.2.3). ``initial`` seeds the
    set of points to keep away from (e.g. already known view points).

    Cost per sample is O(pool); a fresh pool costs O(pool * samples so far). Suited to small
    sets such as view-point candidates.
    """

    def __init__(self, space: ConfigurationSpace, active_joints=None, base=None, seed: int = 0,
                 pool_size: int = 2000, source=None, initial: np.ndarray | None = None):
        self.space = space
        self.source = source if source is not None else UniformSampler(space, active_joints, base, seed)
        self.active_joints = self.source.active_joints
        self.base = self.source.base
        self.pool_size = int(pool_size)
        self.points = np.empty((0, space.dof)) if initial is None else np.atleast_2d(np.asarray(initial, dtype=float))
        self._pool = np.empty((0, space.dof))
        self._clearance = np.empty(0)

    def _refill(self) -> None:
        self._pool = self.source.sample(self.pool_size)
        self._clearance = np.full(len(self._pool), np.inf)
        for first in range(0, len(self.points), 64):
            chunk = self.points[first:first + 64]
            near = np.abs(self._pool[:, None, :] - chunk[None, :, :]) @ self.space.unit_weights
            self._clearance = np.minimum(self._clearance, near.min(axis=1))

    def sample(self, n: int) -> np.ndarray:
        chosen = np.empty((n, self.space.dof))
        committed = 0
        for k in range(n):
            if len(self._pool) == 0 or self._clearance.max() == -np.inf:
                self.points = np.concatenate([self.points, chosen[committed:k]])
                committed = k
                self._refill()
            best = int(np.argmax(self._clearance))
            chosen[k] = self._pool[best]
            self._clearance = np.minimum(self._clearance, self.space.distance(self._pool, chosen[k]))
            self._clearance[best] = -np.inf  # used
        self.points = np.concatenate([self.points, chosen[committed:]])
        return chosen


def _gaussian_neighbours(space, active, Q: np.ndarray, length: float, rng) -> np.ndarray:
    """Gaussian perturbations of the active joints whose expected weighted L1 length is
    ``length`` (metric units), clipped to the limits."""
    weights = space.unit_weights[active]
    span = space.upper[active] - space.lower[active]
    # a joint of weight 0 moves nothing: perturb it over its range instead
    sigma = np.where(weights > 0, length * math.sqrt(math.pi / 2) / (len(active) * np.maximum(weights, 1e-300)), span)
    neighbours = Q.copy()
    neighbours[:, active] += rng.standard_normal((len(Q), len(active))) * sigma
    return space.clip(neighbours)


class _FilterSampler(ABC):
    """A filter on a base sampler: draws candidates from ``source`` in batches, keeps what
    :meth:`_select` returns, and stops after ``max_candidates_per_sample * n`` candidates, so
    one call may return fewer than ``n`` samples (the work per call stays bounded). Filters
    that perturb candidates draw from ``self.rng`` (seeded with ``seed``)."""

    def __init__(self, source, checker, max_candidates_per_sample: int = 100, seed: int = 0):
        self.source = source
        self.space = source.space
        self.checker = checker
        self.active_joints = source.active_joints
        self.base = source.base
        self.max_candidates = int(max_candidates_per_sample)
        self.rng = np.random.default_rng(seed)

    def _length(self, value: float | None) -> float:
        """A length parameter in metric units; by default 10 resolutions."""
        return 10.0 * self.space.resolution if value is None else float(value)

    def sample(self, n: int) -> np.ndarray:
        found, budget = [], self.max_candidates * n
        batch = max(16, 4 * n)
        while budget > 0 and sum(len(f) for f in found) < n:
            candidates = self.source.sample(min(batch, budget))
            budget -= len(candidates)
            found.append(self._select(candidates))
        return np.concatenate(found)[:n] if found else np.empty((0, self.space.dof))

    @abstractmethod
    def _select(self, candidates: np.ndarray) -> np.ndarray:
        """The samples this filter makes of a batch of candidates."""


class BridgeSampler(_FilterSampler):
    """Bridge test (Hsu, Jiang, Reif, Sun 2003): a free midpoint between two colliding
    configurations about ``length`` metric units apart (default 10 resolutions), i.e. a sample
    inside a narrow passage."""

    def __init__(self, source, checker, length: float | None = None, seed: int = 0,
                 max_candidates_per_sample: int = 100):
        super().__init__(source, checker, max_candidates_per_sample, seed)
        self.length = self._length(length)

    def _select(self, candidates: np.ndarray) -> np.ndarray:
        first = candidates[~self.checker.is_valid_batch(candidates)]
        if len(first) == 0:
            return first
        second = _gaussian_neighbours(self.space, self.active_joints, first, 2 * self.length, self.rng)
        blocked = ~self.checker.is_valid_batch(second)
        middle = 0.5 * (first[blocked] + second[blocked])
        return middle[self.checker.is_valid_batch(middle)] if len(middle) else middle


class NearObstacleSampler(_FilterSampler):
    """Free configurations near the boundary of C_occ (Gaussian sampling: Boor, Overmars,
    van der Stappen 1999): of a candidate and a Gaussian neighbour about ``distance`` metric
    units away (default 10 resolutions), keep the free one when exactly one of them is free."""

    def __init__(self, source, checker, distance: float | None = None, seed: int = 0,
                 max_candidates_per_sample: int = 100):
        super().__init__(source, checker, max_candidates_per_sample, seed)
        self.distance = self._length(distance)

    def _select(self, candidates: np.ndarray) -> np.ndarray:
        second = _gaussian_neighbours(self.space, self.active_joints, candidates, self.distance, self.rng)
        free_first = self.checker.is_valid_batch(candidates)
        free_second = self.checker.is_valid_batch(second)
        return np.concatenate([candidates[free_first & ~free_second], second[free_second & ~free_first]])


class FarFromObstacleSampler(_FilterSampler):
    """Free configurations with clearance: the candidate and the 2k corners of its weighted-L1
    ball of radius ``clearance`` (metric units, default 10 resolutions; one corner per active
    joint and direction) must all be free. Keeps samples away from C_occ, e.g. for robust view
    points. Deterministic given its source (``seed`` is the filters' common argument)."""

    def __init__(self, source, checker, clearance: float | None = None, seed: int = 0,
                 max_candidates_per_sample: int = 100):
        super().__init__(source, checker, max_candidates_per_sample, seed)
        self.clearance = self._length(clearance)
        weights = self.space.unit_weights[self.active_joints]
        offsets = np.zeros((2 * len(self.active_joints), self.space.dof))
        for k, (joint, weight) in enumerate(zip(self.active_joints, weights)):
            step = self.clearance / weight if weight > 0 else 0.0
            offsets[2 * k, joint], offsets[2 * k + 1, joint] = step, -step
        self._offsets = offsets

    def _select(self, candidates: np.ndarray) -> np.ndarray:
        candidates = candidates[self.checker.is_valid_batch(candidates)]
        if len(candidates) == 0:
            return candidates
        corners = (candidates[:, None, :] + self._offsets[None, :, :]).reshape(-1, self.space.dof)
        inside = self.space.contains(corners)
        free = np.zeros(len(corners), dtype=bool)
        free[inside] = self.checker.is_valid_batch(corners[inside])
        # a corner beyond a joint limit is not an obstacle
        clear = (free | ~inside).reshape(len(candidates), -1).all(axis=1)
        return candidates[clear]


def make_sampler(choice, space: ConfigurationSpace, active_joints, base, seed: int, checker=None):
    """The sampler a planner uses: a catalogue name or a :class:`SamplerChoice` built for the
    problem's active joints, start and seed (a filter also needs the planner's ``checker``), or
    a ready sampler object used as it is.

    Base samplers are built as ``Class(space, active_joints=, base=, seed=, **parameters)``,
    filters as ``Class(source, checker, seed=, **parameters)``; a ``source`` parameter names
    the base sampler built first (docs/architecture.md, "The catalogue")."""
    if isinstance(choice, str):
        choice = catalog.sampler_choice(choice)
    if not isinstance(choice, SamplerChoice):
        return choice
    entry = catalog.sampler(choice.name)
    parameters = choice.parameters.model_dump()
    if "source" in parameters:
        parameters["source"] = make_sampler(parameters["source"], space, active_joints, base, seed, checker)
    if entry.kind == "filter":
        if checker is None:
            raise ValueError(f"sampler {choice.name!r} keeps samples by checking them: it needs the collision checker")
        source = parameters.pop("source")
        return entry.sampler_class()(source, checker, seed=seed, **parameters)
    return entry.sampler_class()(space, active_joints=active_joints, base=base, seed=seed, **parameters)


class SampleStream:
    """One configuration at a time from a batched sampler (``next()`` is ``None`` when a
    filtering sampler found nothing this round, so the planner can check its termination)."""

    def __init__(self, sampler, batch: int = 64):
        self.sampler = sampler
        self.batch = int(batch)
        self.drawn = 0
        self._buffer = np.empty((0, 0))
        self._next = 0

    def next(self) -> np.ndarray | None:
        if self._next >= len(self._buffer):
            self._buffer = self.sampler.sample(self.batch)
            self._next = 0
            if len(self._buffer) == 0:
                return None
        q = self._buffer[self._next]
        self._next += 1
        self.drawn += 1
        return q

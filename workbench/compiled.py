"""Every compiled kernel of the workbench, declared with one decorator, :func:`kernel`.

A kernel is numba's ``njit`` with a policy that keeps the first compile short
(docs/architecture.md, "Compiled kernels"):

* **its code is cached on disk** (``cache=True``): a second process loads it in milliseconds;
* **one signature**: a call from another kernel types its arguments without their literal
  values, so a constant argument (``0``, ``True``, a module constant) never compiles a
  second specialization of the callee;
* **inlining is LLVM's** (``inline=True`` is numba's ``forceinline``: an LLVM attribute),
  never numba's IR inlining (``inline="always"``), which copies and types a whole call tree
  again at every call site: it made the first compile take 5 CPU-minutes and 5 GB;
* **flags stated, not inherited**: numba lets a callee compiled inside another kernel's
  compile inherit some of that caller's flags, so what a helper became depended on which
  kernel reached it first. Here every kernel states its own.

Each module with kernels also declares how to **prepare** them (:func:`preparation_step`):
call its entry kernels once on small inputs of the types the product passes, which compiles
them on a cold cache and loads them on a warm one. :func:`prepare` runs the steps not yet run
in this process, in order, and reports what each cost; every timed run of the product starts
its clock after the steps it needs (docs/architecture.md, "Compiled kernels").
"""

from __future__ import annotations

import resource
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numba
from numba.core import types

_KERNELS: list = []


def _plain_argument_types(dispatcher) -> None:
    """Make calls from other kernels type their arguments as plain types: numba compiles a
    callee for the exact argument types of each call site, literal values included."""
    resolve = dispatcher.get_call_template

    def get_call_template(args, kws):
        return resolve(tuple(types.unliteral(a) for a in args), {k: types.unliteral(v) for k, v in kws.items()})

    dispatcher.get_call_template = get_call_template


def kernel(function: Callable | None = None, /, *, inline: bool = False, allocates: bool = True,
           error_model: str = "numpy", boundscheck: bool = False):
    """Compile ``function`` as a workbench kernel (see the module docstring).

    ``inline``: LLVM inlines it into every kernel that calls it (small helpers of hot loops).
    ``allocates=False``: it neither allocates nor returns arrays, so it runs without numba's
    reference counting (cheaper in hot loops; numba refuses to compile it if it allocates).
    ``error_model``: ``"numpy"`` (division by zero gives inf or nan) or ``"python"`` (raises).
    """

    def decorate(python_function: Callable):
        dispatcher = numba.njit(python_function, cache=True, forceinline=inline, _nrt=allocates,
                                error_model=error_model, boundscheck=boundscheck)
        _plain_argument_types(dispatcher)
        _KERNELS.append(dispatcher)
        return dispatcher

    return decorate if function is None else decorate(function)


def registered() -> list:
    """The dispatchers of every kernel imported so far, in the order they were declared."""
    return list(_KERNELS)


def kernel_name(dispatcher) -> str:
    return f"{dispatcher.py_func.__module__}.{dispatcher.py_func.__qualname__}"


# ---------------------------------------------------------------------- preparation
@dataclass(frozen=True)
class Step:
    """One preparation step: the kernels of one purpose, compiled or loaded by ``run``."""

    name: str
    order: int
    serves: str
    run: Callable[[], None]


@dataclass(frozen=True)
class StepReport:
    """What one step cost in this process: wall and CPU seconds, and whether anything had to
    be compiled (a cold cache) rather than loaded."""

    name: str
    serves: str
    wall_s: float
    cpu_s: float
    compiled: int
    peak_rss_mb: float

    def to_dict(self) -> dict:
        return {"name": self.name, "serves": self.serves, "wall_s": round(self.wall_s, 3),
                "cpu_s": round(self.cpu_s, 3), "compiled": self.compiled, "peak_rss_mb": round(self.peak_rss_mb, 1)}


_STEPS: dict[str, Step] = {}
_DONE: dict[str, StepReport] = {}
_LOCK = threading.Lock()


def preparation_step(name: str, order: int, serves: str):
    """Declare the function below as the preparation step ``name`` (run in ``order``;
    ``serves`` says what for, in progress messages)."""

    def register(function: Callable[[], None]):
        _STEPS[name] = Step(name, order, serves, function)
        return function

    return register


def steps(names: Iterable[str] | None = None) -> list[Step]:
    """The declared steps (those of the modules imported so far) in order, or the named ones."""
    if names is None:
        return sorted(_STEPS.values(), key=lambda step: step.order)
    names = list(names)
    unknown = [name for name in names if name not in _STEPS]
    if unknown:
        raise ValueError(f"unknown preparation step(s) {unknown}; known: {[s.name for s in steps()]}")
    return sorted((_STEPS[name] for name in set(names)), key=lambda step: step.order)


def is_prepared(names: Iterable[str] | None = None) -> bool:
    return all(step.name in _DONE for step in steps(names))


def _compiles() -> int:
    return sum(sum(dispatcher.stats.cache_misses.values()) for dispatcher in _KERNELS)


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def prepare(names: Iterable[str] | None = None,
            progress: Callable[[int, int, Step, StepReport | None], None] | None = None) -> list[StepReport]:
    """Run the steps ``names`` (None: every declared step) that this process has not run yet,
    in order; returns their reports. ``progress(done, total, step, report)`` is called before
    each step (``report`` None) and after it. Thread-safe: a second caller waits."""
    with _LOCK:
        todo = [step for step in steps(names) if step.name not in _DONE]
        reports = []
        for done, step in enumerate(todo):
            if progress is not None:
                progress(done, len(todo), step, None)
            wall, cpu, compiles = time.perf_counter(), time.process_time(), _compiles()
            step.run()
            report = StepReport(step.name, step.serves, time.perf_counter() - wall, time.process_time() - cpu,
                                _compiles() - compiles, _peak_rss_mb())
            _DONE[step.name] = report
            reports.append(report)
            if progress is not None:
                progress(done + 1, len(todo), step, report)
        return reports


def prepared_reports() -> list[StepReport]:
    """The reports of every step run in this process so far."""
    return list(_DONE.values())

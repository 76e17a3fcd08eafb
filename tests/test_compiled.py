"""The compiled-kernel policy (workbench/compiled.py): one signature per kernel, preparation
steps run once, in order, with their reports."""

from __future__ import annotations

import numpy as np
import pytest

from workbench import compiled
from workbench.compiled import kernel, preparation_step


def test_a_constant_argument_compiles_no_second_specialization():
    """numba compiles a callee for the exact argument types of each call site, literal values
    included; a kernel types them as plain types, so constants share the one signature."""

    @kernel(inline=True, allocates=False)
    def scaled(x, factor, flag):
        return x * factor if flag else x

    @kernel
    def caller(values):
        total = scaled(values[0], 2, True) + scaled(values[1], 3, False)
        for i in range(values.shape[0]):
            total += scaled(values[i], i, i > 0)
        return total

    assert caller(np.arange(3.0)) == 0 + 1 + (0 + 1 + 4)
    assert len(scaled.signatures) == 1
    assert [str(t) for t in scaled.signatures[0]] == ["float64", "int64", "bool"]
    assert scaled in compiled.registered() and caller in compiled.registered()


def test_allocates_false_refuses_an_allocation():
    from numba.core.errors import TypingError

    @kernel(allocates=False)
    def allocating(n):
        return np.zeros(n).sum()

    with pytest.raises(TypingError, match="Only accept returning of array passed into the function"):
        allocating(3)


def test_steps_run_once_in_order_and_report(monkeypatch):
    monkeypatch.setattr(compiled, "_STEPS", {})
    monkeypatch.setattr(compiled, "_DONE", {})
    ran = []
    preparation_step("second", order=20, serves="the second thing")(lambda: ran.append("second"))
    preparation_step("first", order=10, serves="the first thing")(lambda: ran.append("first"))
    seen = []
    reports = compiled.prepare(progress=lambda done, total, step, report: seen.append((done, total, step.name,
                                                                                      report is None)))
    assert ran == ["first", "second"]
    assert seen == [(0, 2, "first", True), (1, 2, "first", False), (1, 2, "second", True), (2, 2, "second", False)]
    assert [r.name for r in reports] == ["first", "second"] and all(r.compiled == 0 for r in reports)
    assert compiled.is_prepared() and compiled.prepare() == [] and ran == ["first", "second"]
    with pytest.raises(ValueError, match=r"unknown preparation step\(s\) \['third'\]"):
        compiled.prepare(["third"])


def test_the_product_declares_its_steps_in_the_order_of_need():
    import workbench

    workbench.import_kernels()
    names = [step.name for step in compiled.steps()]
    assert names == ["kinematics", "allowed collisions", "batch checks", "line checks", "shortcut", "voxel checks",
                     "ray casting"]

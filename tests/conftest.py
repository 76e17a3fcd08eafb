"""Shared fixtures: built-in robots, seeded obstacle layouts, Debian's chromium."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from workbench.collision.checker import Obstacle
from workbench.model.robot import Robot


@pytest.fixture
def idle_engine(tmp_path):
    """An engine over a fresh store, not started: scenes and notifications, no jobs."""
    from workbench.server.engine import Engine
    from workbench.server.store import Store

    engine = Engine(Store(tmp_path / "data"), max_concurrent_jobs=1, warmup_scene=None)
    yield engine
    engine.store.close()


@pytest.fixture(scope="session")
def kr16() -> Robot:
    return Robot.load("kr16")


@pytest.fixture(scope="session")
def justin() -> Robot:
    return Robot.load("justin")


def random_boxes(count: int, seed: int, low=(-1.0, -1.0, 0.0), high=(1.0, 1.0, 2.0), keep_out: float = 0.45):
    """Boxes of random size and orientation in a cell, none over the robot's base column."""
    rng = np.random.default_rng(seed)
    boxes = []
    while len(boxes) < count:
        centre = rng.uniform(low, high)
        if np.linalg.norm(centre[:2]) < keep_out:
            continue
        rotation = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
        boxes.append(Obstacle.box(f"box{len(boxes)}", rng.uniform(0.05, 0.3, 3), centre, rotation))
    return boxes


def boundary_configurations(is_valid, lower, upper, count: int, seed: int, offset: float = 1e-5):
    """Pairs of configurations just either side of the free/colliding boundary.

    Bisects random lines between a valid and an invalid configuration (judged by
    ``is_valid``) onto the boundary, then steps ``offset`` (joint units, ~10-20 µm of motion)
    to either side: closer than about a micrometre python-fcl's own GJK tolerance makes fcl
    disagree with itself depending on the argument order, so no answer is defined there.
    """
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        a, b = rng.uniform(lower, upper), rng.uniform(lower, upper)
        va, vb = is_valid(a), is_valid(b)
        if va == vb:
            continue
        free, hit = (a, b) if va else (b, a)
        direction = (hit - free) / np.max(np.abs(hit - free))
        while np.max(np.abs(free - hit)) > 1e-9:
            middle = 0.5 * (free + hit)
            if is_valid(middle):
                free = middle
            else:
                hit = middle
        near_free, near_hit = free - offset * direction, hit + offset * direction
        if is_valid(near_free) and not is_valid(near_hit):
            found += [near_free, near_hit]
    return np.array(found[:count])


CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


@pytest.fixture(scope="module")
def browser():
    """Debian's chromium through Playwright (never a browser download of its own)."""
    if not shutil.which(CHROMIUM):
        if os.environ.get("CI"):
            pytest.fail("chromium is missing: .ci/run installs it (apt-get install chromium)")
        pytest.skip("Debian's chromium is not installed (apt-get install chromium)")
    playwright_api = pytest.importorskip("playwright.sync_api")
    with playwright_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        yield browser
        browser.close()

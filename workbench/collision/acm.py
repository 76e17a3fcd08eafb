"""The allowed-collision matrix: robot link pairs that self-collision checking skips.

Links joined by a joint (rigidly attached links count as one body), pairs listed in the
robot's groups file or SRDF, and pairs never in contact over many random configurations
(sampled once per robot with the compiled filters and cached under the hash of the robot's
files, as MoveIt's setup assistant does).
"""

from __future__ import annotations

import hashlib
import json
import logging
from itertools import combinations
from pathlib import Path

import numpy as np

from workbench.collision import kernels as gk
from workbench.collision.robot_layout import kinematics_arrays, robot_primitives, self_pair_arrays
from workbench.model.robot import Robot
from workbench.paths import CACHE_DIR, atomic_write

ACM_SAMPLES = 20_000
DEFAULT_MARGIN = 1e-4  # metres: filters decide a pair only when it is clear by this much
log = logging.getLogger(__name__)
_ACM_VERSION = 1


def rigid_bodies(robot: Robot) -> dict[str, int]:
    """Map each link to its rigid body: links joined by fixed joints share one."""
    body = {link: i for i, link in enumerate(robot.links)}
    parent_joint = {j.child: j for j in robot.joints.values()}
    for link in robot.links[1:]:
        joint = parent_joint[link]
        if joint.type == "fixed":
            body[link] = body[joint.parent]
    return body


def adjacent_pairs(robot: Robot) -> set[frozenset[str]]:
    """Link pairs on one rigid body or on two bodies joined by a joint."""
    body = rigid_bodies(robot)
    touching_bodies = {frozenset((body[j.parent], body[j.child])) for j in robot.joints.values()}
    pairs = set()
    for a, b in combinations(robot.links, 2):
        if body[a] == body[b] or frozenset((body[a], body[b])) in touching_bodies:
            pairs.add(frozenset((a, b)))
    return pairs


def allowed_collisions(robot: Robot, samples: int = ACM_SAMPLES, seed: int = 0) -> dict[frozenset[str], str]:
    """The allowed-collision matrix: link pair -> why it is not checked.

    Reasons: ``adjacent``, ``allowed`` (groups file), ``never`` (never in contact in
    ``samples`` random configurations; undecided pairs count as contact), ``always`` (in
    contact in every sample — like MoveIt's setup assistant; usually a modelling error, so it
    is logged as a warning). Sampled pairs are cached under the robot's files' hash.
    """
    cached = getattr(robot, "_acm_cache", {}).get((samples, seed))
    if cached is not None:
        return cached
    reasons: dict[frozenset[str], str] = {pair: "adjacent" for pair in adjacent_pairs(robot)}
    for pair in robot.allowed_collisions:
        reasons.setdefault(pair, "allowed")
    links_with_shapes = sorted({s.link for s in robot.shapes}, key=robot.links.index)
    candidates = [frozenset(p) for p in combinations(links_with_shapes, 2) if frozenset(p) not in reasons]
    if samples > 0 and candidates:
        sampled = _sampled_reasons(robot, candidates, samples, seed)
        always = sorted(tuple(sorted(pair)) for pair, reason in sampled.items() if reason == "always")
        if always:
            log.warning("robot %s: link pairs in contact in every one of %d samples are not checked "
                        "(check the model or list them under allowed_collisions): %s", robot.name, samples, always)
        reasons.update(sampled)
    if not hasattr(robot, "_acm_cache"):
        robot._acm_cache = {}
    robot._acm_cache[(samples, seed)] = reasons
    return reasons


def _cache_path(robot: Robot, samples: int, seed: int) -> Path:
    digest = hashlib.sha256()
    meshes = sorted({s.shape.source for s in robot.shapes if s.shape.source})
    for file in [robot.urdf_path, *([robot.groups_path] if robot.groups_path else []), *meshes]:
        digest.update(Path(file).read_bytes())
    digest.update(f"{samples}:{seed}:{_ACM_VERSION}".encode())
    return CACHE_DIR / "acm" / f"{robot.name}-{digest.hexdigest()[:16]}.json"


def count_self_contacts(robot: Robot, shape_pairs: np.ndarray, Q: np.ndarray, prims=None) -> np.ndarray:
    """Per pair of robot shapes (rows of shape indices), in how many configurations of ``Q``
    the filters do not prove it apart (column 0) and prove it in contact (column 1)."""
    prims = robot_primitives(robot, cover_meshes=False) if prims is None else prims
    robot_arrays = prims.arrays()
    counts = np.zeros((len(shape_pairs), 2), dtype=np.int64)
    gk.self_pair_contacts(np.ascontiguousarray(Q, dtype=np.float64), kinematics_arrays(robot, np.eye(4)), robot_arrays,
                          self_pair_arrays(shape_pairs, robot_arrays[7], DEFAULT_MARGIN), DEFAULT_MARGIN, counts)
    return counts


def _sampled_reasons(robot: Robot, candidates: list[frozenset[str]], samples: int, seed: int) -> dict[frozenset[str], str]:
    path = _cache_path(robot, samples, seed)
    try:
        stored = json.loads(path.read_text())
        return {frozenset(pair): reason for *pair, reason in stored["pairs"]}
    except (OSError, ValueError, KeyError, TypeError):
        pass
    prims = robot_primitives(robot, cover_meshes=False)   # one primitive per shape: pairs by shape index
    prim_pairs, owners = [], []
    for index, pair in enumerate(candidates):
        a, b = tuple(pair)
        for i, si in enumerate(robot.shapes):
            for j, sj in enumerate(robot.shapes):
                if i < j and {si.link, sj.link} == {a, b}:
                    prim_pairs.append((i, j))
                    owners.append(index)
    rng = np.random.default_rng(seed)
    Q = rng.uniform(np.nan_to_num(robot.lower, neginf=-np.pi), np.nan_to_num(robot.upper, posinf=np.pi), (samples, robot.dof))
    counts = count_self_contacts(robot, np.array(prim_pairs, dtype=np.int64).reshape(-1, 2), Q, prims)
    touched = np.zeros(len(candidates), dtype=np.int64)
    hits = np.full(len(candidates), samples, dtype=np.int64)
    for (maybe, hit), owner in zip(counts, owners):
        touched[owner] += maybe
        hits[owner] = min(hits[owner], samples) if hit == samples else 0
    reasons = {}
    for index, pair in enumerate(candidates):
        if touched[index] == 0:
            reasons[pair] = "never"
        elif hits[index] == samples:
            reasons[pair] = "always"
    rows = [[*sorted(pair), reason] for pair, reason in reasons.items()]
    try:
        atomic_write(path, json.dumps({"version": _ACM_VERSION, "samples": samples, "pairs": rows}))
    except OSError:
        pass  # a read-only cache only costs the sampling next time
    return reasons

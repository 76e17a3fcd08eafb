"""SRDF as MoveIt writes it: groups (joints, links, chains, subgroups), group states,
disabled collisions, virtual joints, end effectors and passive joints.

A group's joints are resolved the way MoveIt resolves them: a ``<link>`` adds the link's
parent joint, a ``<joint>`` the joint, a ``<chain base_link tip_link>`` the parent joints of
the links from the tip up to (not including) the base, a subgroup its own joints. Of these,
only planned joints form our group (ordered as in the kinematic tree, like MoveIt's
variable order): fixed, mimic, passive and locked joints are left out with a warning, so an
SRDF whose ``hand`` group names a fixed joint loads. Passive joints are not planned; they
stay at their rest value (zero, clipped into the limits). Names the URDF does not know (a
joint or link of a group, a passive joint, a joint of a group state, a disabled pair) are
skipped with a warning that names them, as MoveIt's SRDF reader does; malformed XML, missing
attributes, non-finite values and cyclic subgroups are errors.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING
from xml.etree import ElementTree

if TYPE_CHECKING:
    from workbench.model.robot import Robot

log = logging.getLogger(__name__)
MAX_STATE_VALUE = 1000.0  # rad or m, as the joint limits of workbench.model.robot
_UNSUPPORTED = ("disable_default_collisions", "enable_collisions", "link_sphere_approximation")


class SrdfError(ValueError):
    """An SRDF that cannot be used; the message names the file and the element."""


@dataclass
class GroupSpec:
    name: str
    joints: list[str] = field(default_factory=list)
    links: list[str] = field(default_factory=list)
    chains: list[tuple[str, str]] = field(default_factory=list)
    subgroups: list[str] = field(default_factory=list)


@dataclass
class Srdf:
    """The parsed file, before it is resolved against a robot."""

    path: Path
    groups: dict[str, GroupSpec]
    states: list[tuple[str, str, dict[str, float]]]         # (name, group, joint values)
    disabled: list[tuple[str, str]]
    virtual_joints: list[dict[str, str]]
    end_effectors: dict[str, dict[str, str]]
    passive_joints: list[str]
    unsupported: list[str]


def _attribute(element, name: str, path: Path) -> str:
    value = element.get(name)
    if not value:
        raise SrdfError(f"SRDF {path.name}: <{element.tag}> needs the attribute {name!r}")
    return value


def read_srdf(path: Path) -> Srdf:
    """Parse an SRDF file (no robot needed yet)."""
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as error:
        raise SrdfError(f"malformed SRDF {path.name}: {error}") from error
    groups: dict[str, GroupSpec] = {}
    for element in root.findall("group"):
        spec = GroupSpec(_attribute(element, "name", path))
        for child in element:
            if child.tag == "joint":
                spec.joints.append(_attribute(child, "name", path))
            elif child.tag == "link":
                spec.links.append(_attribute(child, "name", path))
            elif child.tag == "chain":
                spec.chains.append((_attribute(child, "base_link", path), _attribute(child, "tip_link", path)))
            elif child.tag == "group":
                spec.subgroups.append(_attribute(child, "name", path))
        if spec.name in groups:
            raise SrdfError(f"SRDF {path.name}: group {spec.name!r} is defined twice")
        groups[spec.name] = spec
    states = []
    for element in root.findall("group_state"):
        values = {}
        for joint in element.findall("joint"):
            text = _attribute(joint, "value", path)
            try:
                value = float(text.split()[0])
            except (ValueError, IndexError):
                value = math.nan
            if not math.isfinite(value) or abs(value) > MAX_STATE_VALUE:
                raise SrdfError(f"SRDF {path.name}: group_state {element.get('name')!r} gives joint "
                                f"{joint.get('name')!r} the value {text!r}, not a finite number within "
                                f"+-{MAX_STATE_VALUE:g}")
            values[_attribute(joint, "name", path)] = value
        states.append((_attribute(element, "name", path), _attribute(element, "group", path), values))
    disabled = [(_attribute(d, "link1", path), _attribute(d, "link2", path)) for d in root.findall("disable_collisions")]
    virtual = [{key: _attribute(v, key, path) for key in ("name", "type", "parent_frame", "child_link")}
               for v in root.findall("virtual_joint")]
    end_effectors = {}
    for element in root.findall("end_effector"):
        end_effectors[_attribute(element, "name", path)] = {
            "parent_link": _attribute(element, "parent_link", path), "group": _attribute(element, "group", path),
            "parent_group": element.get("parent_group", "")}
    passive = [_attribute(p, "name", path) for p in root.findall("passive_joint")]
    unsupported = sorted({element.tag for element in root if element.tag in _UNSUPPORTED})
    return Srdf(path, groups, states, disabled, virtual, end_effectors, passive, unsupported)


def group_joints(robot: Robot, srdf: Srdf, name: str, unknown: list[str], _seen: tuple[str, ...] = ()) -> list[str]:
    """Every joint MoveIt puts in group ``name`` (fixed and mimic ones included); names the
    URDF does not know are appended to ``unknown``."""
    if name in _seen:
        raise SrdfError(f"SRDF {srdf.path.name}: groups form a cycle through {name!r}")
    spec, where = srdf.groups[name], f"group {name!r}"
    parent_joint = {j.child: j.name for j in robot.joints.values()}
    joints: list[str] = []
    for joint in spec.joints:
        if joint in robot.joints:
            joints.append(joint)
        else:
            unknown.append(f"{where}: joint {joint!r}")
    for link in spec.links:
        if link not in robot.link_index:
            unknown.append(f"{where}: link {link!r}")
        elif link in parent_joint:
            joints.append(parent_joint[link])
    for base, tip in spec.chains:
        missing = [link for link in (base, tip) if link not in robot.link_index]
        if missing:
            unknown += [f"{where}: chain link {link!r}" for link in missing]
            continue
        chain, link = [], tip
        while link != base:
            if link not in parent_joint:
                raise SrdfError(f"SRDF {srdf.path.name}, {where}: link {base!r} is not above {tip!r}, so they form no chain")
            chain.append(parent_joint[link])
            link = robot.joints[parent_joint[link]].parent
        joints.extend(reversed(chain))
    for subgroup in spec.subgroups:
        if subgroup in srdf.groups:
            joints.extend(group_joints(robot, srdf, subgroup, unknown, (*_seen, name)))
        else:
            unknown.append(f"{where}: subgroup {subgroup!r}")
    return list(dict.fromkeys(joints))


def passive_rest_values(srdf: Srdf, joints: dict) -> dict[str, float]:
    """The values the URDF's passive joints are held at: zero clipped into their limits."""
    return {name: min(max(0.0, joints[name].lower), joints[name].upper) if joints[name].type != "fixed" else 0.0
            for name in srdf.passive_joints if name in joints}


def apply_srdf(robot: Robot, srdf: Srdf) -> list[str]:
    """Resolve the SRDF against ``robot``: groups, named configurations (group states),
    allowed collisions, end effectors (the first one's parent link is the tool link) and
    the virtual joint. Returns the warnings, which are also logged."""
    warnings = [f"SRDF {srdf.path.name}: <{tag}> is not supported and was ignored" for tag in srdf.unsupported]
    unknown = [f"passive joint {name!r}" for name in srdf.passive_joints if name not in robot.joints]
    order = {name: robot.link_index[joint.child] for name, joint in robot.joints.items()}
    for name in srdf.groups:
        joints = group_joints(robot, srdf, name, unknown)
        planned = sorted((j for j in joints if j in robot.joint_index), key=order.__getitem__)
        left_out = [j for j in joints if j not in robot.joint_index]
        if left_out:
            warnings.append(f"SRDF {srdf.path.name}: group {name!r} leaves out joints that are not planned "
                            f"(fixed, mimic, passive or locked): {left_out}")
        if planned:
            robot.groups[name] = planned
        else:
            warnings.append(f"SRDF {srdf.path.name}: group {name!r} has no planned joint and is not a planning group")
    for link1, link2 in srdf.disabled:
        missing = [link for link in (link1, link2) if link not in robot.link_index]
        if missing:
            unknown.append(f"disable_collisions {link1!r}-{link2!r}: link {missing[0]!r}")
        else:
            robot.allowed_collisions.add(frozenset((link1, link2)))
    for name, group, values in srdf.states:
        if group not in srdf.groups:
            unknown.append(f"group_state {name!r}: group {group!r}")
            continue
        unknown += [f"group_state {name!r}: joint {j!r}" for j in values if j not in robot.joints]
        planned = {j: v for j, v in values.items() if j in robot.joint_index}
        key = name if name not in robot.named_configurations else f"{group}/{name}"
        robot.named_configurations[key] = robot.configuration(planned)
    for name, effector in srdf.end_effectors.items():
        if effector["parent_link"] not in robot.link_index:
            raise SrdfError(f"SRDF {srdf.path.name}: end_effector {name!r} names unknown link {effector['parent_link']!r}")
        robot.end_effectors[name] = dict(effector)
    if srdf.end_effectors:
        robot.tool_link = next(iter(srdf.end_effectors.values()))["parent_link"]
    for virtual in srdf.virtual_joints:
        if virtual["child_link"] != robot.links[0]:
            raise SrdfError(f"SRDF {srdf.path.name}: virtual joint {virtual['name']!r} attaches "
                            f"{virtual['child_link']!r}, but the URDF's root link is {robot.links[0]!r}")
        if virtual["type"] != "fixed":
            warnings.append(f"SRDF {srdf.path.name}: virtual joint {virtual['name']!r} is {virtual['type']}; "
                            "it is held fixed (place the robot with the scene's base pose, or model a mobile "
                            "base as prismatic x, y and a revolute yaw joint)")
        robot.virtual_joint = dict(virtual)
    if unknown:
        warnings.append(f"SRDF {srdf.path.name} names what {robot.urdf_path.name} does not have (skipped): "
                        + "; ".join(unknown))
    for warning in warnings:
        log.warning("%s", warning)
    return warnings

"""Generate ``justin.urdf``: a Justin-like humanoid (DLR Rollin' Justin) built from primitives.

Re-run from the repository root (or anywhere) with::

    python robots/justin/generate.py

The script is deterministic and rewrites ``justin.urdf`` next to itself.  Joint groups,
presets and named configurations live in the hand-written ``justin.yaml``.

Model: holonomic base (x, y, yaw) -> torso yaw + one coupled bending DoF (mimic joints keep
the chest upright) -> chest carrying two 7-DoF LWR-III-like arms and a pan/tilt head; each
arm ends in a 4-finger hand (3 DoF per finger, fingertip joint = mimic of flex2 at 0.5).
Collision geometry uses only boxes, spheres and cylinders.  A capsule is a cylinder plus two
spheres centred exactly on the ends of the cylinder axis (the loader fuses them).
Zero pose: all joints 0, arms stretched down and outward along their joint 1 axes (30 deg
below the horizontal), palms facing down.  The arm bases are mounted at that slant, as on the
real robot, so that a random arm motion rarely sweeps through the chest: with it a random
no-hands configuration is free about 3/4 of the time, as in the study (76.5 %).  The slim
chest, the finger widths (3 cm fingers 3.1 cm apart) and the opposed thumb follow the same
measure: random hand configurations are mostly self-colliding. One hand is free 22 % of the
time, all 43 joints 3.6 % (the study: 0.744 %); the difference lies in the 1 mm clearance
between neighbouring fingers and their abduction range, which the published dimensions give
only roughly (docs/task_planning.md, "Table 4.2 fidelity").
"""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

# --- Dimensions [m, deg] --------------------------------------------------------------------
# Public approximate dimensions of DLR Rollin' Justin, its DLR LWR III arms and DLR Hand II
# hands (from published overviews); rounded, not exact CAD values.
BASE_SIZE = (0.80, 0.60, 0.50)         # mobile base body (x, y, z); bottom on the floor
BASE_X_RANGE = (0.0, 3.4)              # holonomic base workspace
BASE_Y_RANGE = (0.0, 3.6)
PEDESTAL_RADIUS, PEDESTAL_HEIGHT = 0.13, 0.15   # torso yaw unit on top of the base
TORSO_SEGMENT, TORSO_RADIUS = 0.30, 0.08        # two torso links of the coupled bend
TORSO_BEND_RANGE = (-10, 70)           # deg; beyond ~75 the folded torso hits its pedestal
CHEST_SIZE = (0.20, 0.18, 0.22)        # upper torso box, from the last torso joint up
YOKE_SIZE = (0.10, 0.16, 0.06)         # neck block on top of the chest box, between the
                                       # arm bases (which carry the arms clear of the chest)
SHOULDER_Z = 0.23                      # shoulder (arm joint 2) above the last torso joint
SHOULDER_Y = 0.255                     # half shoulder spacing -> 0.51 m apart
SHOULDER_CANT = 60.0                   # joint 1 axis: 60 deg out from straight down
ARM_BASE = 0.12                        # LWR joint 1 -> joint 2 (shoulder)
UPPER_ARM, FOREARM, FLANGE = 0.40, 0.39, 0.118  # shoulder-elbow, elbow-wrist, wrist-flange
UPPER_ARM_RADIUS, FOREARM_RADIUS, WRIST_RADIUS, FLANGE_RADIUS = 0.065, 0.06, 0.055, 0.04
WRIST_CLEARANCE = 0.10                 # forearm capsule axis ends this far before the wrist
ARM_LIMITS = [(-170, 170), (-120, 120), (-170, 170), (-120, 120),
              (-170, 170), (-45, 80), (-45, 135)]
PALM_SIZE = (0.10, 0.04, 0.12)         # (spread, thickness, length) from the flange
FINGER_BASE_Z, THUMB_BASE_Z = 0.14, 0.10        # finger bases beyond the flange
FINGER_SPACING, THUMB_X, THUMB_TILT = 0.031, 0.068, 20.0
THUMB_OPPOSITION = 90.0                # deg about the thumb's own axis
PHALANGES = (0.075, 0.040, 0.040)      # proximal, middle, distal
FINGER_RADIUS, KNUCKLE_RADIUS = 0.015, 0.015
FINGERS = ("thumb", "index", "middle", "ring")
HEAD_NECK, HEAD_RADIUS = 0.10, 0.11

MATERIALS = {"base_grey": (0.25, 0.25, 0.28, 1), "torso_silver": (0.75, 0.76, 0.78, 1),
             "lwr_blue": (0.20, 0.35, 0.65, 1), "joint_grey": (0.45, 0.45, 0.48, 1),
             "hand_dark": (0.15, 0.15, 0.15, 1), "head_white": (0.92, 0.92, 0.92, 1)}


def fmt(*values):
    """Stable number formatting (no '-0', 6 significant digits)."""
    return " ".join(f"{round(v, 9) + 0.0:.6g}" for v in values)


# --- Geometry helpers: each returns a list of (tag, attributes, xyz, rpy) --------------------
def box(size, xyz=(0, 0, 0)):
    return [("box", {"size": fmt(*size)}, xyz, (0, 0, 0))]


def sphere(r, xyz=(0, 0, 0)):
    return [("sphere", {"radius": fmt(r)}, xyz, (0, 0, 0))]


def cylinder(r, z0, z1, x=0.0, y=0.0):
    """Cylinder along the link z axis from z0 to z1."""
    return [("cylinder", {"radius": fmt(r), "length": fmt(z1 - z0)},
             (x, y, (z0 + z1) / 2), (0, 0, 0))]


def capsule(r, z0, z1):
    """Capsule along the link z axis: cylinder z0..z1 plus end spheres at z0 and z1."""
    return cylinder(r, z0, z1) + sphere(r, (0, 0, z0)) + sphere(r, (0, 0, z1))


# --- URDF element helpers --------------------------------------------------------------------
def add_link(robot, name, shapes=(), material=None):
    link = ET.SubElement(robot, "link", name=name)
    for kind in ("visual", "collision"):
        for tag, attrs, xyz, rpy in shapes:
            elem = ET.SubElement(link, kind)
            ET.SubElement(elem, "origin", xyz=fmt(*xyz), rpy=fmt(*rpy))
            ET.SubElement(ET.SubElement(elem, "geometry"), tag, attrs)
            if kind == "visual" and material:
                ET.SubElement(elem, "material", name=material)
    return link


def add_joint(robot, name, jtype, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0),
              axis=None, limits=None, mimic=None, effort=100.0, velocity=1.0):
    """limits in metres/radians; mimic = (joint, multiplier)."""
    joint = ET.SubElement(robot, "joint", name=name, type=jtype)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    ET.SubElement(joint, "origin", xyz=fmt(*xyz), rpy=fmt(*rpy))
    if axis is not None:
        ET.SubElement(joint, "axis", xyz=fmt(*axis))
    if limits is not None:
        ET.SubElement(joint, "limit", lower=fmt(limits[0]), upper=fmt(limits[1]),
                      effort=fmt(effort), velocity=fmt(velocity))
    if mimic is not None:
        ET.SubElement(joint, "mimic", joint=mimic[0], multiplier=fmt(mimic[1]), offset="0")
    return joint


def deg(lo, hi):
    return (math.radians(lo), math.radians(hi))


X, Y, Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)


# --- Robot parts -----------------------------------------------------------------------------
def add_base_and_torso(robot):
    add_link(robot, "world")
    add_link(robot, "base_x_link")
    add_link(robot, "base_y_link")
    add_link(robot, "base_link", box(BASE_SIZE, (0, 0, BASE_SIZE[2] / 2)), "base_grey")
    add_joint(robot, "base_x", "prismatic", "world", "base_x_link", axis=X,
              limits=BASE_X_RANGE, effort=1000)
    add_joint(robot, "base_y", "prismatic", "base_x_link", "base_y_link", axis=Y,
              limits=BASE_Y_RANGE, effort=1000)
    add_joint(robot, "base_yaw", "revolute", "base_y_link", "base_link", axis=Z,
              limits=deg(-180, 180), effort=1000)

    add_link(robot, "torso_yaw_link", cylinder(PEDESTAL_RADIUS, 0, PEDESTAL_HEIGHT), "joint_grey")
    add_link(robot, "torso_link_1", capsule(TORSO_RADIUS, 0, TORSO_SEGMENT), "torso_silver")
    add_link(robot, "torso_link_2", capsule(TORSO_RADIUS, 0, TORSO_SEGMENT), "torso_silver")
    yoke_z = CHEST_SIZE[2] + YOKE_SIZE[2] / 2
    add_link(robot, "chest", box(CHEST_SIZE, (0, 0, CHEST_SIZE[2] / 2))
             + box(YOKE_SIZE, (0, 0, yoke_z)), "torso_silver")
    add_joint(robot, "torso_yaw", "revolute", "base_link", "torso_yaw_link",
              xyz=(0, 0, BASE_SIZE[2]), axis=Z, limits=deg(-170, 170), effort=500)
    # One bending DoF q: +q, -2q, +q about y, so the chest stays upright.
    add_joint(robot, "torso_bend", "revolute", "torso_yaw_link", "torso_link_1",
              xyz=(0, 0, PEDESTAL_HEIGHT), axis=Y, limits=deg(*TORSO_BEND_RANGE), effort=500)
    add_joint(robot, "torso_bend_2", "revolute", "torso_link_1", "torso_link_2",
              xyz=(0, 0, TORSO_SEGMENT), axis=Y,
              limits=deg(-2 * TORSO_BEND_RANGE[1], -2 * TORSO_BEND_RANGE[0]),
              mimic=("torso_bend", -2.0), effort=500)
    add_joint(robot, "torso_bend_3", "revolute", "torso_link_2", "chest",
              xyz=(0, 0, TORSO_SEGMENT), axis=Y, limits=deg(*TORSO_BEND_RANGE),
              mimic=("torso_bend", 1.0), effort=500)


def add_head(robot):
    top = CHEST_SIZE[2] + YOKE_SIZE[2]
    add_link(robot, "head_pan_link", cylinder(0.045, 0, HEAD_NECK), "joint_grey")
    add_link(robot, "head_link", sphere(HEAD_RADIUS, (0, 0, HEAD_RADIUS))
             + box((0.06, 0.16, 0.05), (0.09, 0, HEAD_RADIUS)), "head_white")
    add_joint(robot, "head_pan", "revolute", "chest", "head_pan_link", xyz=(0, 0, top),
              axis=Z, limits=deg(-90, 90), effort=20)
    add_joint(robot, "head_tilt", "revolute", "head_pan_link", "head_link",
              xyz=(0, 0, HEAD_NECK), axis=Y, limits=deg(-30, 45), effort=20)


def add_arm(robot, side, sy):
    """7-DoF LWR-III-like arm; sy = -1 (right, -y side) or +1 (left).

    The arm frame has z along the arm of the zero pose (down and outward) and x forward, so
    joints 1/3/5/7 turn about the arm (z) and joints 2/4/6 about y; a positive joint 2 swings
    the arm forward (90 deg: horizontally forward, whatever the slant).
    """
    cant = math.radians(SHOULDER_CANT)
    # joint 1 sits ARM_BASE up the slanted arm axis from the shoulder (joint 2)
    j1_xyz = (0, sy * (SHOULDER_Y - ARM_BASE * math.sin(cant)),
              SHOULDER_Z + ARM_BASE * math.cos(cant))
    half_upper, elbow_to_j5 = UPPER_ARM / 2, 0.20
    offsets = [j1_xyz, (0, 0, ARM_BASE), (0, 0, half_upper), (0, 0, half_upper),
               (0, 0, elbow_to_j5), (0, 0, FOREARM - elbow_to_j5), (0, 0, 0)]
    wrist_r, flange_r = WRIST_RADIUS, FLANGE_RADIUS
    shapes = [capsule(0.075, 0, ARM_BASE),                       # 1: LWR base / shoulder
              capsule(UPPER_ARM_RADIUS, 0, half_upper),          # 2: upper arm, part 1
              capsule(UPPER_ARM_RADIUS, 0, half_upper),          # 3: upper arm, part 2
              capsule(FOREARM_RADIUS, 0, elbow_to_j5),           # 4: elbow + forearm
              # 5: forearm, ending short of the wrist so that joint 6 can bend fully
              capsule(wrist_r, 0, FOREARM - elbow_to_j5 - WRIST_CLEARANCE),
              sphere(wrist_r),                                   # 6: wrist ball
              # 7: flange disc, clear of the forearm at any joint 6 angle
              capsule(flange_r, 0.06, FLANGE - flange_r)]
    parent = "chest"
    for i in range(7):
        link = f"{side}_arm_link_{i + 1}"
        add_link(robot, link, shapes[i], "joint_grey" if i in (0, 5) else "lwr_blue")
        rpy = (math.pi + sy * cant, 0, 0) if i == 0 else (0, 0, 0)
        add_joint(robot, f"{side}_arm_{i + 1}", "revolute", parent, link, xyz=offsets[i],
                  rpy=rpy, axis=Z if i % 2 == 0 else Y, limits=deg(*ARM_LIMITS[i]),
                  effort=176 if i < 2 else 100 if i < 4 else 30, velocity=1.9)
        parent = link
    add_hand(robot, side, parent, sy)


def add_hand(robot, side, parent, sy):
    """Palm at the flange; palm plane = hand x-z, fingers curl towards -y (the body)."""
    s = -sy   # mirror: right hand as is, left hand turned by pi about the arm axis
    hand = f"{side}_hand"
    add_link(robot, hand, box(PALM_SIZE, (0, 0, PALM_SIZE[2] / 2)), "hand_dark")
    add_joint(robot, f"{side}_hand_mount", "fixed", parent, hand, xyz=(0, 0, FLANGE),
              rpy=(0, 0, 0 if s > 0 else math.pi))
    # the thumb is turned about its own axis so that it curls across the palm towards the fingers
    bases = {"thumb": ((s * THUMB_X, 0, THUMB_BASE_Z),
                       (0, s * math.radians(THUMB_TILT), s * math.radians(THUMB_OPPOSITION))),
             "index": ((s * FINGER_SPACING, 0, FINGER_BASE_Z), (0, 0, 0)),
             "middle": ((0, 0, FINGER_BASE_Z), (0, 0, 0)),
             "ring": ((-s * FINGER_SPACING, 0, FINGER_BASE_Z), (0, 0, 0))}
    prox, mid, dist = PHALANGES
    for finger in FINGERS:
        f = f"{side}_{finger}"
        xyz, rpy = bases[finger]
        add_link(robot, f"{f}_base", sphere(KNUCKLE_RADIUS), "joint_grey")
        add_link(robot, f"{f}_proximal", capsule(FINGER_RADIUS, 0, prox), "hand_dark")
        add_link(robot, f"{f}_middle", capsule(FINGER_RADIUS, 0, mid), "hand_dark")
        add_link(robot, f"{f}_distal", capsule(FINGER_RADIUS, 0, dist - FINGER_RADIUS),
                 "hand_dark")
        add_joint(robot, f"{f}_abd", "revolute", hand, f"{f}_base", xyz=xyz, rpy=rpy,
                  axis=Y, limits=deg(-30, 30), effort=5)
        add_joint(robot, f"{f}_flex1", "revolute", f"{f}_base", f"{f}_proximal",
                  axis=X, limits=deg(-20, 86), effort=5)
        add_joint(robot, f"{f}_flex2", "revolute", f"{f}_proximal", f"{f}_middle",
                  xyz=(0, 0, prox), axis=X, limits=deg(-8, 96), effort=5)
        add_joint(robot, f"{f}_flex3", "revolute", f"{f}_middle", f"{f}_distal",
                  xyz=(0, 0, mid), axis=X, limits=deg(-4, 48),
                  mimic=(f"{f}_flex2", 0.5), effort=5)


def build():
    robot = ET.Element("robot", name="justin")
    robot.append(ET.Comment(" Generated by generate.py - do not edit by hand; re-run the script. "))
    for name, rgba in MATERIALS.items():
        ET.SubElement(ET.SubElement(robot, "material", name=name), "color", rgba=fmt(*rgba))
    add_base_and_torso(robot)
    add_head(robot)
    add_arm(robot, "right", -1)
    add_arm(robot, "left", +1)
    return ET.ElementTree(robot)


def main():
    tree = build()
    ET.indent(tree, space="  ")
    out = Path(__file__).resolve().with_name("justin.urdf")
    tree.write(out, encoding="utf-8", xml_declaration=True)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

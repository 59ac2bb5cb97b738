"""Writes urdf/kuka_kr16_2.urdf: the KUKA KR 16-2 (16 kg class, roll-bend-roll wrist).

Run: PYTHONPATH=. python scripts/make_kuka_kr16_2.py   (rewrites the file; the numbers are
below)

Sources, all public:
- Kinematics, joint ranges and speeds: KUKA Roboter GmbH, "Specification KR 16-2", as
  transcribed in ROS-Industrial's kuka_experimental, kuka_kr16_support/urdf/
  kr16_2_macro.xacro (joint origins and axes in ROS-Industrial's convention: at q = 0 the
  link arm and the arm point along +x; A1 and A4, A6 turn about -z and -x, KUKA's
  directions). A2 0.675 m above the floor and 0.26 m in front of A1, link arm 0.68 m, arm
  0.67 m with A4 0.035 m below A3, the flange 0.158 m beyond the wrist centre (reach
  1.611 m).
- Mass: the specification's weight, about 235 kg, the only mass KUKA publishes. Its split
  over the links is ours (``LINKS`` below): each link a solid box or cylinder of its
  envelope, the column and the link arm heaviest, the arm carrying the A4-A6 motors behind
  A3 (a counterweight to the wrist, as on the real arm). Inertias are those solids'.
- Limits: velocity the specification's (A1-A3 156 deg/s, A4-A5 330 deg/s, A6 615 deg/s).
  KUKA publishes no axis torques; the effort limits are derived from the specification's
  rating (``effort`` below): the torque each joint needs to hold the rated payload
  (16 kg, its centre of mass ``PAYLOAD_OFFSET_M`` out from the flange along its normal,
  our assumption) where it loads the joint most, plus what it takes to bring the load to
  the joint's rated speed in ``ACCELERATION_TIME_S`` (our assumption): for A1-A3 the arm
  stretched horizontally; for A4 and A5 the payload and the wrist's links at their
  distance from the wrist centre, horizontal and square to the axis; for A6 the payload's
  centre of mass ``PAYLOAD_OFFSET_M`` off the axis.
- Viscous damping: not published; the project arm's (5, 5, 3, 0.5, 0.5, 0.5 N m s/rad).
"""

import math

import numpy as np

from grinding.model.robot import MODELS_DIR

OUT = MODELS_DIR / "kuka_kr16_2.urdf"
RATED_PAYLOAD_KG = 16.0
PAYLOAD_OFFSET_M = 0.1
"""m: the rated payload's centre of mass beyond the flange, along its normal."""
ACCELERATION_TIME_S = 0.25
"""s: from rest to the rated speed, the stretched arm with its rated payload."""

DEG = math.pi / 180
JOINTS = [  # name, parent, child, origin xyz, axis, lower, upper (deg), speed (deg/s), damping
    ("joint_a1", "base_link", "link_1", (0, 0, 0.675), (0, 0, -1), -185, 185, 156, 5.0),
    ("joint_a2", "link_1", "link_2", (0.26, 0, 0), (0, 1, 0), -155, 35, 156, 5.0),
    ("joint_a3", "link_2", "link_3", (0.68, 0, 0), (0, 1, 0), -130, 154, 156, 3.0),
    ("joint_a4", "link_3", "link_4", (0.67, 0, -0.035), (-1, 0, 0), -350, 350, 330, 0.5),
    ("joint_a5", "link_4", "link_5", (0, 0, 0), (0, 1, 0), -130, 130, 330, 0.5),
    ("joint_a6", "link_5", "link_6", (0, 0, 0), (-1, 0, 0), -350, 350, 615, 0.5),
]
FLANGE = (0.158, 0.0, 0.0)  # tool0 on link_6 ($FLANGE: z out of the flange)

# Each link: parts (mass kg, shape, size m, centre in the link frame m); shape "box"
# (x, y, z sides) or "cyl_x" / "cyl_y" / "cyl_z" (radius, length) along that axis.
LINKS = {
    "base_link": [(55.0, "box", (0.5, 0.5, 0.25), (0.0, 0.0, 0.125))],
    "link_1": [(85.0, "box", (0.45, 0.40, 0.43), (0.05, 0.0, -0.2))],      # column, A1-A2
    "link_2": [(45.0, "box", (0.80, 0.16, 0.22), (0.34, 0.0, 0.0))],       # link arm
    "link_3": [(15.0, "box", (0.20, 0.25, 0.20), (-0.15, 0.0, 0.05)),      # A4-A6 motors
               (25.0, "cyl_x", (0.075, 0.45), (0.225, 0.0, -0.02))],       # arm tube
    "link_4": [(7.0, "cyl_x", (0.065, 0.18), (-0.13, 0.0, 0.0))],          # in-line wrist
    "link_5": [(2.5, "cyl_y", (0.06, 0.15), (0.0, 0.0, 0.0))],             # A5 housing
    "link_6": [(0.5, "cyl_x", (0.05, 0.078), (0.119, 0.0, 0.0))],          # A6, flange
}
COLORS = {"base_link": "0.15 0.15 0.15 1", "link_6": "0.3 0.3 0.3 1"}
ORANGE = "1.0 0.4 0.0 1"


def _solid(mass, shape, size):
    """The rotational inertia (3x3) of a solid about its centre."""
    if shape == "box":
        a, b, c = size
        return mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    r, h = size
    axial, radial = mass * r * r / 2, mass * (3 * r * r + h * h) / 12
    k = "xyz".index(shape[-1])
    d = np.full(3, radial)
    d[k] = axial
    return np.diag(d)


def mass_properties(parts):
    """(mass, centre of mass, inertia about it) of a link's parts."""
    m = sum(p[0] for p in parts)
    com = sum(p[0] * np.array(p[3]) for p in parts) / m
    inertia = np.zeros((3, 3))
    for mass, shape, size, centre in parts:
        d = np.array(centre) - com
        inertia += _solid(mass, shape, size) + mass * (d @ d * np.eye(3) - np.outer(d, d))
    return m, com, inertia


def _loads():
    """Per joint: (gravity torque N m, inertia about its axis kg m^2) of the load it must
    hold where that loads it most (module docstring): the links beyond it and the rated
    payload."""
    positions = {"base_link": np.zeros(3)}
    for name, parent, child, xyz, *_ in JOINTS:
        positions[child] = positions[parent] + np.array(xyz)
    bodies = []  # (name, mass, centre of mass in W at q = 0, inertia about it)
    for name, parts in LINKS.items():
        m, com, inertia = mass_properties(parts)
        bodies.append((name, m, positions[name] + com, inertia))
    wrist = positions["link_4"]
    flange = positions["link_6"] + np.array(FLANGE)
    bodies.append(("payload", RATED_PAYLOAD_KG, flange + [PAYLOAD_OFFSET_M, 0, 0],
                   np.zeros((3, 3))))
    order = [j[2] for j in JOINTS]
    g = 9.81
    loads = []
    for i, (name, parent, child, xyz, axis, *_rest) in enumerate(JOINTS):
        a = np.array(axis, float)
        beyond = [b for b in bodies if b[0] in set(order[i:]) | {"payload"}]
        torque = inertia = 0.0
        for body, m, com, I in beyond:
            if i < 3:  # stretched horizontally: the lever is the distance across the axis
                r = com - positions[child]
                lever = np.linalg.norm(np.cross(a, r)) if a[2] == 0 else 0.0
                r_perp = r - (r @ a) * a
                inertia += a @ I @ a + m * (r_perp @ r_perp)
            elif i < 5:  # A4, A5: at its distance from the wrist centre, square to the axis
                lever = np.linalg.norm(com - wrist)
                inertia += a @ I @ a + m * lever**2
            else:  # A6: the payload off the axis
                lever = PAYLOAD_OFFSET_M if body == "payload" else 0.0
                inertia += a @ I @ a + m * lever**2
            torque += m * g * lever
        loads.append((torque, inertia))
    return loads


def effort():
    """N m per joint, rounded up to 5 N m (module docstring)."""
    return [5 * math.ceil((g + I * speed * DEG / ACCELERATION_TIME_S) / 5)
            for (g, I), (*_, speed, _d) in zip(_loads(), JOINTS)]


def _geometry(shape, size, centre):
    rpy = {"box": "0 0 0", "cyl_x": "0 1.5707963267948966 0",
           "cyl_y": "1.5707963267948966 0 0", "cyl_z": "0 0 0"}[shape]
    xyz = " ".join(f"{v:g}" for v in centre)
    geom = (f'<box size="{" ".join(f"{v:g}" for v in size)}"/>' if shape == "box"
            else f'<cylinder radius="{size[0]:g}" length="{size[1]:g}"/>')
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>\n        <geometry>{geom}</geometry>'


def urdf() -> str:
    efforts = effort()
    lines = ['<?xml version="1.0"?>', "<!-- Written by scripts/make_kuka_kr16_2.py, which "
             "documents every number: edit it, not this file.", "     KUKA KR 16-2: a 16 kg "
             "class 6-R arm with a roll-bend-roll wrist (A4, A5, A6 meet at",
             "     the wrist centre). Kinematics, ranges and speeds from KUKA's specification "
             "(via",
             "     ROS-Industrial kuka_kr16_support); 235 kg in all, split over the links by "
             "us;", f"     effort limits derived from the 16 kg rating: {efforts} N m.",
             "     Flange: the frame tool0 (KUKA's $FLANGE, z out of the flange).",
             "     Units: m, kg, kg m^2, rad, rad/s, N m, N m s/rad. -->",
             '<robot name="kuka_kr16_2" xmlns:drake="http://drake.mit.edu">']
    for name, parts in LINKS.items():
        m, com, I = mass_properties(parts)
        color = COLORS.get(name, ORANGE)
        lines.append(f'  <link name="{name}">')
        lines.append("    <inertial>")
        lines.append(f'      <origin xyz="{com[0]:.6g} {com[1]:.6g} {com[2]:.6g}" rpy="0 0 0"/>')
        lines.append(f'      <mass value="{m:g}"/>')
        lines.append(f'      <inertia ixx="{I[0, 0]:.6g}" ixy="{I[0, 1]:.6g}" ixz="{I[0, 2]:.6g}" '
                     f'iyy="{I[1, 1]:.6g}" iyz="{I[1, 2]:.6g}" izz="{I[2, 2]:.6g}"/>')
        lines.append("    </inertial>")
        for mass, shape, size, centre in parts:
            g = _geometry(shape, size, centre)
            lines.append(f"    <visual>\n        {g}\n        <material name=\"{name}\">"
                         f"<color rgba=\"{color}\"/></material>\n    </visual>")
            lines.append(f"    <collision>\n        {g}\n    </collision>")
        lines.append("  </link>")
    for (name, parent, child, xyz, axis, lo, hi, speed, damping), e in zip(JOINTS, efforts):
        lines += [f'  <joint name="{name}" type="revolute">',
                  f'    <parent link="{parent}"/>', f'    <child link="{child}"/>',
                  f'    <origin xyz="{" ".join(f"{v:g}" for v in xyz)}" rpy="0 0 0"/>',
                  f'    <axis xyz="{" ".join(f"{v:g}" for v in axis)}"/>',
                  f'    <limit lower="{lo * DEG:.6f}" upper="{hi * DEG:.6f}" '
                  f'velocity="{speed * DEG:.6f}" effort="{e}"/>',
                  f'    <dynamics damping="{damping:g}" friction="0"/>', "  </joint>",
                  f'  <transmission type="SimpleTransmission" name="{name}_transmission">',
                  f'    <joint name="{name}"/>', f'    <actuator name="{name}_motor"/>',
                  "  </transmission>"]
    lines.append(f'  <frame name="tool0" link="link_6" xyz="{" ".join(f"{v:g}" for v in FLANGE)}"'
                 ' rpy="0 1.5707963267948966 0"/>')
    members = "".join(f'<drake:member link="{n}"/>' for n in LINKS)
    lines += ['  <drake:collision_filter_group name="arm">', f"    {members}",
              '    <drake:ignored_collision_filter_group name="arm"/>',
              "  </drake:collision_filter_group>", "</robot>", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    OUT.write_text(urdf())
    print(f"{OUT}: effort limits {effort()} N m")

"""Writes an industrial arm's URDF from its specification: the shared part of
``make_kuka_*.py``, each of which holds one arm's numbers and says where they come from.

An arm (``Arm``): its joints (origins, axes, ranges, speeds, damping), its links as solid
boxes and cylinders of their envelopes (the masses split over the links by the script, the
inertias those solids'), the flange frame ``tool0``, and the rated payload from which the
effort limits are derived (``effort``): the torque each joint needs to hold the rated payload
(its centre of mass ``payload_offset_m`` out from the flange along its normal) where it loads
the joint most, plus what it takes to bring the load to the joint's rated speed in
``acceleration_time_s``: for joints 1-3 the arm stretched horizontally; for 4 and 5 the
payload and the wrist's links at their distance from the wrist centre, horizontal and square
to the axis; for 6 the payload's centre of mass ``payload_offset_m`` off the axis.
"""

import dataclasses as dc
import math

import numpy as np

DEG = math.pi / 180
ORANGE = "1.0 0.4 0.0 1"


@dc.dataclass(frozen=True)
class Arm:
    """One arm's numbers (units: m, kg, deg, deg/s, N m s/rad)."""

    name: str
    header: tuple
    """The URDF's comment, opened and line by line ("{effort}": the effort limits); the
    flange's and the units' lines and the close follow."""
    joints: tuple
    """(name, parent, child, origin xyz, axis, lower, upper (deg), speed (deg/s), damping)."""
    flange: tuple
    """tool0 on the last link (KUKA's $FLANGE: z out of the flange)."""
    links: dict
    """Each link: parts (mass kg, shape, size m, centre in the link frame m); shape "box"
    (x, y, z sides) or "cyl_x" / "cyl_y" / "cyl_z" (radius, length) along that axis."""
    rated_payload_kg: float
    payload_offset_m: float = 0.1
    acceleration_time_s: float = 0.25
    colors: dict = dc.field(default_factory=lambda: {"base_link": "0.15 0.15 0.15 1",
                                                     "link_6": "0.3 0.3 0.3 1"})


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


def _loads(arm: Arm):
    """Per joint: (gravity torque N m, inertia about its axis kg m^2) of the load it must
    hold where that loads it most (module docstring): the links beyond it and the rated
    payload."""
    positions = {"base_link": np.zeros(3)}
    for name, parent, child, xyz, *_ in arm.joints:
        positions[child] = positions[parent] + np.array(xyz)
    bodies = []  # (name, mass, centre of mass in W at q = 0, inertia about it)
    for name, parts in arm.links.items():
        m, com, inertia = mass_properties(parts)
        bodies.append((name, m, positions[name] + com, inertia))
    wrist = positions["link_4"]
    flange = positions["link_6"] + np.array(arm.flange)
    bodies.append(("payload", arm.rated_payload_kg, flange + [arm.payload_offset_m, 0, 0],
                   np.zeros((3, 3))))
    order = [j[2] for j in arm.joints]
    g = 9.81
    loads = []
    for i, (name, parent, child, xyz, axis, *_rest) in enumerate(arm.joints):
        a = np.array(axis, float)
        beyond = [b for b in bodies if b[0] in set(order[i:]) | {"payload"}]
        torque = inertia = 0.0
        for body, m, com, I in beyond:
            if i < 3:  # stretched horizontally: the lever is the distance across the axis
                r = com - positions[child]
                lever = np.linalg.norm(np.cross(a, r)) if a[2] == 0 else 0.0
                r_perp = r - (r @ a) * a
                inertia += a @ I @ a + m * (r_perp @ r_perp)
            elif i < 5:  # 4, 5: at its distance from the wrist centre, square to the axis
                lever = np.linalg.norm(com - wrist)
                inertia += a @ I @ a + m * lever**2
            else:  # 6: the payload off the axis
                lever = arm.payload_offset_m if body == "payload" else 0.0
                inertia += a @ I @ a + m * lever**2
            torque += m * g * lever
        loads.append((torque, inertia))
    return loads


def effort(arm: Arm):
    """N m per joint, rounded up to 5 N m (module docstring)."""
    return [5 * math.ceil((g + I * speed * DEG / arm.acceleration_time_s) / 5)
            for (g, I), (*_, speed, _d) in zip(_loads(arm), arm.joints)]


def _geometry(shape, size, centre):
    rpy = {"box": "0 0 0", "cyl_x": "0 1.5707963267948966 0",
           "cyl_y": "1.5707963267948966 0 0", "cyl_z": "0 0 0"}[shape]
    xyz = " ".join(f"{v:g}" for v in centre)
    geom = (f'<box size="{" ".join(f"{v:g}" for v in size)}"/>' if shape == "box"
            else f'<cylinder radius="{size[0]:g}" length="{size[1]:g}"/>')
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>\n        <geometry>{geom}</geometry>'


def urdf(arm: Arm) -> str:
    """The URDF's text."""
    efforts = effort(arm)
    header = [line.replace("{effort}", str(efforts)) for line in arm.header]
    lines = ['<?xml version="1.0"?>', *header,
             "     Flange: the frame tool0 (KUKA's $FLANGE, z out of the flange).",
             "     Units: m, kg, kg m^2, rad, rad/s, N m, N m s/rad. -->",
             f'<robot name="{arm.name}" xmlns:drake="http://drake.mit.edu">']
    for name, parts in arm.links.items():
        m, com, I = mass_properties(parts)
        color = arm.colors.get(name, ORANGE)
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
    for (name, parent, child, xyz, axis, lo, hi, speed, damping), e in zip(arm.joints, efforts):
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
    lines.append(f'  <frame name="tool0" link="link_6" '
                 f'xyz="{" ".join(f"{v:g}" for v in arm.flange)}" rpy="0 1.5707963267948966 0"/>')
    members = "".join(f'<drake:member link="{n}"/>' for n in arm.links)
    lines += ['  <drake:collision_filter_group name="arm">', f"    {members}",
              '    <drake:ignored_collision_filter_group name="arm"/>',
              "  </drake:collision_filter_group>", "</robot>", ""]
    return "\n".join(lines)


def write(arm: Arm, path) -> None:
    """Writes ``arm``'s URDF to ``path`` and says what its effort limits came to."""
    path.write_text(urdf(arm))
    print(f"{path}: effort limits {effort(arm)} N m")

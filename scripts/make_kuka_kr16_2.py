"""Writes urdf/kuka_kr16_2.urdf: the KUKA KR 16-2 (16 kg class, roll-bend-roll wrist).

Run: PYTHONPATH=. python scripts/make_kuka_kr16_2.py   (rewrites the file; the numbers are
below, the rest is scripts/arm_urdf.py's)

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
  rating, 16 kg, 0.1 m beyond the flange, brought to the rated speed in 0.25 s (our
  assumptions; ``arm_urdf.effort``).
- Viscous damping: not published; the project arm's (5, 5, 3, 0.5, 0.5, 0.5 N m s/rad).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from arm_urdf import Arm, write  # noqa: E402

from grinding.model.robot import MODELS_DIR  # noqa: E402

KR16_2 = Arm(
    name="kuka_kr16_2",
    header=("<!-- Written by scripts/make_kuka_kr16_2.py, which documents every number: edit "
            "it, not this file.",
            "     KUKA KR 16-2: a 16 kg class 6-R arm with a roll-bend-roll wrist (A4, A5, A6 "
            "meet at",
            "     the wrist centre). Kinematics, ranges and speeds from KUKA's specification "
            "(via",
            "     ROS-Industrial kuka_kr16_support); 235 kg in all, split over the links by us;",
            "     effort limits derived from the 16 kg rating: {effort} N m."),
    joints=(  # name, parent, child, origin xyz, axis, lower, upper, speed, damping
        ("joint_a1", "base_link", "link_1", (0, 0, 0.675), (0, 0, -1), -185, 185, 156, 5.0),
        ("joint_a2", "link_1", "link_2", (0.26, 0, 0), (0, 1, 0), -155, 35, 156, 5.0),
        ("joint_a3", "link_2", "link_3", (0.68, 0, 0), (0, 1, 0), -130, 154, 156, 3.0),
        ("joint_a4", "link_3", "link_4", (0.67, 0, -0.035), (-1, 0, 0), -350, 350, 330, 0.5),
        ("joint_a5", "link_4", "link_5", (0, 0, 0), (0, 1, 0), -130, 130, 330, 0.5),
        ("joint_a6", "link_5", "link_6", (0, 0, 0), (-1, 0, 0), -350, 350, 615, 0.5),
    ),
    flange=(0.158, 0.0, 0.0),
    links={
        "base_link": [(55.0, "box", (0.5, 0.5, 0.25), (0.0, 0.0, 0.125))],
        "link_1": [(85.0, "box", (0.45, 0.40, 0.43), (0.05, 0.0, -0.2))],      # column, A1-A2
        "link_2": [(45.0, "box", (0.80, 0.16, 0.22), (0.34, 0.0, 0.0))],       # link arm
        "link_3": [(15.0, "box", (0.20, 0.25, 0.20), (-0.15, 0.0, 0.05)),      # A4-A6 motors
                   (25.0, "cyl_x", (0.075, 0.45), (0.225, 0.0, -0.02))],       # arm tube
        "link_4": [(7.0, "cyl_x", (0.065, 0.18), (-0.13, 0.0, 0.0))],          # in-line wrist
        "link_5": [(2.5, "cyl_y", (0.06, 0.15), (0.0, 0.0, 0.0))],             # A5 housing
        "link_6": [(0.5, "cyl_x", (0.05, 0.078), (0.119, 0.0, 0.0))],          # A6, flange
    },
    rated_payload_kg=16.0)

if __name__ == "__main__":
    write(KR16_2, MODELS_DIR / "kuka_kr16_2.urdf")

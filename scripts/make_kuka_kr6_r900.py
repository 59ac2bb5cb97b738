"""Writes urdf/kuka_kr6_r900.urdf: the KUKA KR 6 R900 sixx (KR AGILUS; a 6 kg class arm of
0.9 m reach, roll-bend-roll wrist).

Run: PYTHONPATH=. python scripts/make_kuka_kr6_r900.py   (rewrites the file; the numbers are
below, the rest is scripts/arm_urdf.py's)

Sources, all public:
- Kinematics, joint ranges and speeds: KUKA Roboter GmbH, "Specification KR AGILUS sixx", as
  transcribed in ROS-Industrial's kuka_experimental, kuka_kr6_support/urdf/
  kr6r900sixx_macro.xacro (ROS-Industrial's convention, as for the KR 16-2: at q = 0 the link
  arm and the arm point along +x; A1, A4 and A6 turn about -z, -x and -x). A2 0.400 m above
  the floor and 0.025 m in front of A1, link arm 0.455 m, A4 0.035 m above A3, the wrist
  centre 0.420 m beyond it, the flange 0.080 m beyond the wrist centre (reach 0.9 m). A4's
  and A6's joint frames are put on their axes at the wrist centre (the same axes).
- Mass: the specification's weight, about 52 kg, the only mass KUKA publishes. Its split
  over the links is ours (``LINKS`` below), each link a solid box or cylinder of its
  envelope. Inertias are those solids'.
- Limits: velocity the specification's (A1 360, A2 300, A3 360, A4 381, A5 388, A6 615
  deg/s). KUKA publishes no axis torques; the effort limits are derived from the arm's
  maximum payload, 6 kg (the rated payload is 3 kg), 0.1 m beyond the flange, brought to
  the rated speed in 0.25 s (our assumptions; ``arm_urdf.effort``).
- Viscous damping: not published; the KR 16-2 file's (5, 5, 3, 0.5, 0.5, 0.5 N m s/rad).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from arm_urdf import Arm, write  # noqa: E402

from grinding.model.robot import MODELS_DIR  # noqa: E402

KR6_R900 = Arm(
    name="kuka_kr6_r900",
    header=("<!-- Written by scripts/make_kuka_kr6_r900.py, which documents every number: edit "
            "it, not this file.",
            "     KUKA KR 6 R900 sixx (KR AGILUS): a 6 kg class 6-R arm of 0.9 m reach with a",
            "     roll-bend-roll wrist (A4, A5, A6 meet at the wrist centre). Kinematics, ranges",
            "     and speeds from KUKA's specification (via ROS-Industrial kuka_kr6_support);",
            "     52 kg in all, split over the links by us; effort limits derived from the 6 kg",
            "     maximum payload: {effort} N m."),
    joints=(  # name, parent, child, origin xyz, axis, lower, upper, speed, damping
        ("joint_a1", "base_link", "link_1", (0, 0, 0.400), (0, 0, -1), -170, 170, 360, 5.0),
        ("joint_a2", "link_1", "link_2", (0.025, 0, 0), (0, 1, 0), -190, 45, 300, 5.0),
        ("joint_a3", "link_2", "link_3", (0.455, 0, 0), (0, 1, 0), -120, 156, 360, 3.0),
        ("joint_a4", "link_3", "link_4", (0.420, 0, 0.035), (-1, 0, 0), -185, 185, 381, 0.5),
        ("joint_a5", "link_4", "link_5", (0, 0, 0), (0, 1, 0), -120, 120, 388, 0.5),
        ("joint_a6", "link_5", "link_6", (0, 0, 0), (-1, 0, 0), -350, 350, 615, 0.5),
    ),
    flange=(0.080, 0.0, 0.0),
    links={
        "base_link": [(16.5, "box", (0.32, 0.32, 0.20), (0.0, 0.0, 0.10))],
        "link_1": [(13.0, "box", (0.25, 0.22, 0.20), (0.0, 0.0, -0.10))],     # column, A1-A2
        "link_2": [(9.0, "box", (0.55, 0.10, 0.14), (0.2275, 0.0, 0.0))],     # link arm
        "link_3": [(3.0, "box", (0.14, 0.16, 0.14), (-0.06, 0.0, 0.035)),     # A4-A6 motors
                   (5.0, "cyl_x", (0.05, 0.30), (0.20, 0.0, 0.035))],         # arm tube
        "link_4": [(3.5, "cyl_x", (0.045, 0.14), (-0.09, 0.0, 0.0))],         # in-line wrist
        "link_5": [(1.5, "cyl_y", (0.04, 0.10), (0.0, 0.0, 0.0))],            # A5 housing
        "link_6": [(0.3, "cyl_x", (0.03, 0.05), (0.055, 0.0, 0.0))],          # A6, flange
    },
    rated_payload_kg=6.0)

if __name__ == "__main__":
    write(KR6_R900, MODELS_DIR / "kuka_kr6_r900.urdf")

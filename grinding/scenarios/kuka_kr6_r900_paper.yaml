# The paper's scenario on a small arm, a KUKA KR 6 R900 sixx, with the same tool.
#
# The paper's scenario (grinding/scenarios/paper.yaml) on a 6 kg class arm of 0.9 m reach
# with a roll-bend-roll wrist (urdf/kuka_kr6_r900.urdf, made and documented by
# scripts/make_kuka_kr6_r900.py), carrying the same tool (the 5 kg grinder, the disc, the
# F/T sensor and the radars): close to the arm's maximum payload, 6 kg. Everything else is
# the paper's: the wall, the path, 90 N.
#
# The tool's axle is along the flange normal, A6. The arm stands on a 1.0 m riser, 0.65 m
# from the origin, 0.85 m from the wall: the forearm points down to the wall and A5 bends
# ~87 deg, the wrist's axes square to each other (as on the KR 16-2's riser). No q0: the
# start is solved by inverse kinematics (the disc centre at task.start, the disc axis along
# +x), and the gains K_Dn and omega_i come from this arm's model (grinding/model/checks.py).
arm:
  urdf: package://grinding/kuka_kr6_r900.urdf
  flange: tool0                    # KUKA's $FLANGE: z out of the flange
  tool_mount: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, -1.5707963267948966, 0.0]}  # S's x on z
  base: {xyz: [0.65, 0.0, 1.0], rpy: [0.0, 0.0, 0.0]}
task:
  start: [1.43, 0.0, 1.2]          # the paper's: 7 cm in front of the wall

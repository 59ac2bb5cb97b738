# The paper's scenario on a KUKA KR 16-2 arm with the same tool.
#
# The paper's scenario (grinding/scenarios/paper.yaml) on another arm: a KUKA KR 16-2, a 16 kg class
# industrial arm with a roll-bend-roll wrist (urdf/kuka_kr16_2.urdf, made and documented by
# scripts/make_kuka_kr16_2.py), carrying the same tool (the 5 kg grinder, the disc, the F/T
# sensor and the radars). Everything else is the paper's: the wall, the path, 90 N.
#
# The tool's axle is along the flange normal, A6: A6 takes the grinding torque, A4 and A5
# turn the disc onto the wall. The arm stands on a 0.9 m riser, 0.15 m forward: from the
# floor at the origin the wrist would reach the wall with A5 bent only ~12 deg, near the
# wrist's singularity (A4 in line with A6); from the riser the forearm hangs down to the
# wall and A5 bends ~85 deg, the wrist's axes square to each other, and A4, square to the
# disc axle, takes none of the grinding torque (at 50 deg of bend, a 0.5 m riser, it would
# take cos 50 = 64 % of it). No q0: the start is solved by inverse kinematics (the
# disc centre at task.start, the disc axis along +x), and the gains K_Dn and omega_i come
# from this arm's model (grinding/model/checks.py).
arm:
  urdf: package://grinding/kuka_kr16_2.urdf
  flange: tool0                    # KUKA's $FLANGE: z out of the flange
  tool_mount: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, -1.5707963267948966, 0.0]}  # S's x on z
  base: {xyz: [0.15, 0.0, 0.9], rpy: [0.0, 0.0, 0.0]}
task:
  start: [1.43, 0.0, 1.2]          # the paper's: 7 cm in front of the wall

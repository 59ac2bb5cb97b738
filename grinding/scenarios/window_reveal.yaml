# An area ground up to the edge of a window's reveal (a mesh wall).
#
# A wall with a window opening (scripts/make_walls.py): 0.4 m wide, 0.6 m high, its
# reveals 150 mm deep to the frame (y 0.14-0.54 m, z 0.9-1.5 m in W). The area runs beside
# the opening's left reveal, up to its edge, 0.17 m across: vertical 0.2 m passes at most
# 85 mm apart. The scan sees the frame behind the edge, so the planner keeps the disc on
# the wall: the pass by the edge lets the disc hang over it only as far as grinding the
# edge's line needs (the 180 mm disc cannot reach into a 150 mm deep reveal: the rim
# would meet the frame first).
wall:
  shape: mesh
  mesh_file: walls/window_reveal.obj
task:
  area: {origin: [1.5, 0.14, 1.3], along: [0.0, 0.0, -0.2], across: [0.0, -0.17, 0.0]}
  pass_spacing: 0.085
  overlap: 0.09  # the disc's radius: the lead-in and the turns lie beside the area
  force_ramp_s: 1.0  # eq. (14)'s w: at 90 N/s the force's ~16 ms lag is 1.5 N, in its 2 N band
controller:
  ramp_lead: 1.5  # N: eq. (14)'s ramp waits while the force lags more: a disc landing on its rim
  # N: F_0 given, not derived: for the 1 s ramp the arm model gives 0.96 N, closing at
  # 0.45 mm/s, and on the dome the first pass then slides before the force is up
  # (`grinding run dome`: coverage 0.79 against 0.94 at 1.5 N).
  seek_force: 1.5

# An area on a convex dome of 1.5 m radius (a mesh wall), in three passes.
#
# An area on a doubly curved dome section of 1.5 m radius, convex towards the arm
# (scripts/make_walls.py), planned on the plane tangent at its apex: three 0.3 m passes,
# 90 mm apart. The passes' lead-in, a disc radius past the area, lies 24 mm behind that
# plane: the plan's targets go 40 mm behind it, or the approach stops in front of the dome.
# The radars sit 85 mm off the axis in both directions, 120 mm from it: on the dome they
# see it 0.12^2 / (2 x 1.5) = 4.8 mm further than the disc centre, the c^2 kappa / 2 of a
# column of kappa = 1.33 1/m.
wall:
  shape: mesh
  mesh_file: walls/dome.obj
task:
  area: {origin: [1.5, -0.15, 1.32], along: [0.0, 0.3, 0.0], across: [0.0, 0.0, -0.18]}
  pass_spacing: 0.09
  overlap: 0.09  # the disc's radius: the lead-in and the turns lie beside the area
  # N past the area's ends, where the landing and the turns lie: the deepest cut beside
  # the area 1.76 mm (`grinding run dome --no-reference`; 3.24 mm at the task's force)
  force_beside: 20
  force_ramp_s: 1.0  # eq. (14)'s w: at 90 N/s the force's ~16 ms lag is 1.5 N, in its 2 N band
  approach_depth: 0.04
controller:
  ramp_lead: 1.5  # N: eq. (14)'s ramp waits while the force lags more: a disc landing on its rim
  # N: F_0 given, not derived: for the 1 s ramp the arm model gives 0.96 N, closing at
  # 0.45 mm/s, and on the dome the first pass then slides before the force is up
  # (`grinding run dome`: coverage 0.79 against 0.94 at 1.5 N).
  seek_force: 1.5
  wall_curvature_max: 1.33

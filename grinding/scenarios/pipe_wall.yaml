# Passes stepping down towards a 110 mm pipe along the wall (a mesh wall).
#
# A wall with a 110 mm pipe lying along it, its axis at z = 1.0 m, bedded on a 15 mm mortar
# fillet (scripts/make_walls.py). Three 0.3 m passes step down towards it; on the last
# (at z = 1.14 m) the disc's rim runs 7 mm onto the fillet above the pipe. (The tool
# cannot come in there: the pipe stands 110 mm out, in the disc's way.)
wall:
  shape: mesh
  mesh_file: walls/pipe.obj
task:
  area: {origin: [1.5, -0.15, 1.32], along: [0.0, 0.3, 0.0], across: [0.0, 0.0, -0.18]}
  pass_spacing: 0.09
  overlap: 0.09  # the disc's radius: the lead-in and the turns lie beside the area
  # The raster on the area's nominal plane, not the scan's map: the map sees the pipe
  # inside the lowest pass's footprints and the planner would set the disc on it (coverage
  # 0.85, 73 N force error at the touch); on the plane the disc stays clear of it.
  planner: plane
  force_ramp_s: 1.0  # eq. (14)'s w: at 90 N/s the force's ~16 ms lag is 1.5 N, in its 2 N band
controller:
  ramp_lead: 1.5  # N: eq. (14)'s ramp waits while the force lags more: a disc landing on its rim
  # N: F_0 given, not derived: for the 1 s ramp the arm model gives 0.96 N, closing at
  # 0.45 mm/s, and on the dome the first pass then slides before the force is up
  # (`grinding run dome`: coverage 0.79 against 0.94 at 1.5 N).
  seek_force: 1.5

# An area ground right up to a column's outside edge (a mesh wall).
#
# An outside corner, a column's edge (scripts/make_walls.py): the wall turns away from the
# arm at y = 0.25 m, 90 degrees round a 10 mm arris. The area runs up to the edge, 0.17 m
# across: vertical 0.2 m passes at most 85 mm apart. Past the edge the radars see nothing
# within their range (a dropout), or the side face far behind the wall: the scan's map
# holds where they looked and saw nothing, so the planner keeps the disc on the wall, the
# pass by the edge letting the disc hang over it only as far as grinding the edge's line
# needs, and the tool approaches where all four radars see the wall.
wall:
  shape: mesh
  mesh_file: walls/outside_corner.obj
task:
  area: {origin: [1.5, 0.25, 1.3], along: [0.0, 0.0, -0.2], across: [0.0, -0.17, 0.0]}
  pass_spacing: 0.085
  overlap: 0.09  # the disc's radius: the lead-in and the turns lie beside the area
  force_ramp_s: 1.0  # eq. (14)'s w: at 90 N/s the force's ~16 ms lag is 1.5 N, in its 2 N band
controller:
  ramp_lead: 1.5  # N: eq. (14)'s ramp waits while the force lags more: a disc landing on its rim
  # N: F_0 given, not derived: for the 1 s ramp the arm model gives 0.96 N, closing at
  # 0.45 mm/s, and on the dome the first pass then slides before the force is up
  # (`grinding run dome`: coverage 0.79 against 0.94 at 1.5 N).
  seek_force: 1.5

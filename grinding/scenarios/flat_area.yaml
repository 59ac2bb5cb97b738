# The paper's flat wall ground over an area, in three passes 90 mm apart.
#
# The paper's flat wall, ground over an area: three 0.3 m passes, 90 mm apart (the
# reference for the mesh walls' removal maps).
task:
  area: {origin: [1.5, -0.15, 1.32], along: [0.0, 0.3, 0.0], across: [0.0, 0.0, -0.18]}
  pass_spacing: 0.09
  overlap: 0.09  # the disc's radius: the lead-in and the turns lie beside the area
  # N past the area's ends, where the landing and the turns lie: the deepest cut beside
  # the area 1.98 mm (`grinding run flat_area --no-reference`; 3.73 mm at the task's force)
  force_beside: 20
  force_ramp_s: 1.0  # eq. (14)'s w: at 90 N/s the force's ~16 ms lag is 1.5 N, in its 2 N band
controller:
  ramp_lead: 1.5  # N: eq. (14)'s ramp waits while the force lags more: a disc landing on its rim
  # N: F_0 given, not derived: for the 1 s ramp the arm model gives 0.96 N, closing at
  # 0.45 mm/s, and on the dome the first pass then slides before the force is up
  # (`grinding run dome`: coverage 0.79 against 0.94 at 1.5 N).
  seek_force: 1.5

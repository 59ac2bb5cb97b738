# The paper's task on a column of 1 m radius, convex towards the arm.
#
# The paper's task on a vertical column of 1 m radius, convex towards the arm. The task
# tells the controller the most convex wall to expect, so S_f reaches 1 before the disc
# centre touches (the radars, 85 mm off the axis, see the wall 3.6 mm further away).
wall:
  shape: cylinder
  radius: 1.0
controller:
  wall_curvature_max: 1.0

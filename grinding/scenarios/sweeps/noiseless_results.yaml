# The README's Results table: the paper's scenario (noiseless sensors), whole path each:
#   grinding sweep grinding/scenarios/sweeps/noiseless_results.yaml --out out/noiseless --workers 1
# smooth on the flat wall, direct switching, the 10 deg wall, the 1 m column (as
# grinding/scenarios/paper.yaml, tilted_wall.yaml and curved_wall.yaml).
keep_worst: 0
axes:
  case:
    values:
      - {seed: 0}
      - {controller.transition: direct}
      - {wall.yaw_deg: 10.0}
      - {wall.shape: cylinder, wall.radius: 1.0, controller.wall_curvature_max: 1.0}

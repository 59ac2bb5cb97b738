# The realistic sensors' cases, whole path each (~10 s simulated):
#   grinding sweep grinding/scenarios/sweeps/sensor_cases.yaml --out out/sensor_cases --workers 1
# The flat wall at seeds 0, 1, 2; a 5 x stiffer wall yawed 12 deg; a 0.6 m column; a 0.5 x
# softer wall pitched -10 deg (seed 0). The "Realistic sensors" table of the docs' results page.
base: ../realistic_sensors.yaml
keep_worst: 0
axes:
  case:
    values:
      - {seed: 0}
      - {seed: 1}
      - {seed: 2}
      - {contact.pressure_stiffness: 4.0e7, wall.yaw_deg: 12.0}
      - {wall.shape: cylinder, wall.radius: 0.6, controller.wall_curvature_max: {reciprocal_of: wall.radius}}
      - {contact.pressure_stiffness: 4.0e6, wall.pitch_deg: -10.0}

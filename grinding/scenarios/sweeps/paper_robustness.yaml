# The paper's task over 100 seeds, realistic sensors and walls it was not tuned for:
#   grinding sweep grinding/scenarios/sweeps/paper_robustness.yaml --out out/paper_robustness
# Each case runs the whole path (~10 s simulated, ~30 s of one core today).
base: ../realistic_sensors.yaml
seed: 0
cases: 100
keep_worst: 3
axes:
  # The scenario's own seed: sensor noise and the grinding disturbance's draws.
  seed: {count_from: 0}
  # 0.5-10 x the default 8e6 Pa/m (grinding/scenario/, Contact.pressure_stiffness).
  contact.pressure_stiffness: {log_uniform: [4.0e6, 8.0e7]}
  wall.yaw_deg: {uniform: [-15.0, 15.0]}
  wall.pitch_deg: {uniform: [-15.0, 15.0]}
  # Flat, or a vertical column of 0.5-2 m radius; the task tells the controller the most
  # convex wall to expect, as grinding/scenarios/curved_wall.yaml does (1 / radius).
  wall:
    choice:
      - {wall.shape: flat, controller.wall_curvature_max: 0.0}
      - wall.shape: cylinder
        wall.radius: {uniform: [0.5, 2.0]}
        controller.wall_curvature_max: {reciprocal_of: wall.radius}

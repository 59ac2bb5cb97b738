# Which sensor's noise costs what: the paper's path on the flat wall (seed 0, whole path)
# with no noise, each realistic sensor alone, and all three (grinding/scenarios/realistic_sensors.yaml):
#   grinding sweep grinding/scenarios/sweeps/sensor_breakdown.yaml --out out/sensor_breakdown --workers 1
base: ../realistic_sensors.yaml
keep_worst: 0
axes:
  sensors:
    values:
      - {sensors.force_torque.noise_std: [0, 0, 0, 0, 0, 0],
         sensors.force_torque.resolution: [0, 0, 0, 0, 0, 0],
         sensors.radars.noise_std: 0.0,
         sensors.encoders.position_resolution: 0.0, sensors.encoders.velocity_noise_std: 0.0}
      - {sensors.radars.noise_std: 0.0,
         sensors.encoders.position_resolution: 0.0, sensors.encoders.velocity_noise_std: 0.0}
      - {sensors.force_torque.noise_std: [0, 0, 0, 0, 0, 0],
         sensors.force_torque.resolution: [0, 0, 0, 0, 0, 0],
         sensors.encoders.position_resolution: 0.0, sensors.encoders.velocity_noise_std: 0.0}
      - {sensors.force_torque.noise_std: [0, 0, 0, 0, 0, 0],
         sensors.force_torque.resolution: [0, 0, 0, 0, 0, 0],
         sensors.radars.noise_std: 0.0}
      - {seed: 0}

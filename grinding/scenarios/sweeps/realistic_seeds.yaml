# 50 seeds of the realistic sensors (grinding/scenarios/realistic_sensors.yaml) on the paper's flat
# wall, each run to 4.5 s: the approach, the touch, the force ramp and 2.3 s of the steady
# window (the first 0.15 m of sliding along +y at 0.1 m/s and its corner):
#   grinding sweep grinding/scenarios/sweeps/realistic_seeds.yaml --out out/realistic_seeds
base: ../realistic_sensors.yaml
end_time: 4.5
seed: 0
cases: 50
keep_worst: 3
axes:
  seed: {count_from: 0}

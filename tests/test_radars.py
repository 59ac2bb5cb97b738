"""Radar ranges along each beam against analytic ray casts, and the no-return value."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from grinding.model.robot import RADAR_FRAMES
from grinding.plant.radars import NO_RETURN
from grinding.plant.world import build_world, world_plant
from grinding.scenario import Radars, Scenario, Sensors, Wall


def radar_readings(scenario, q=None):
    world = build_world(scenario)
    context = world.CreateDefaultContext()
    plant = world_plant(world)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, scenario.arm.q0 if q is None else q)
    Simulator(world, context).Initialize()  # the radars sample at initialization
    beams = [plant.GetFrameByName(n).CalcPoseInWorld(plant_context) for n in RADAR_FRAMES]
    return world.GetOutputPort("ranges").Eval(context), beams


def plane_range(X_WR, point, normal):
    """t such that o + t d lies on the plane through ``point`` with ``normal``."""
    o, d = X_WR.translation(), X_WR.rotation().matrix()[:, 0]
    return np.dot(normal, np.asarray(point) - o) / np.dot(normal, d)


def normal_from_angles(yaw_deg, pitch_deg):
    y, p = np.radians(yaw_deg), np.radians(pitch_deg)
    # R_z(yaw) R_y(pitch) applied to x.
    return np.array([np.cos(y) * np.cos(p), np.sin(y) * np.cos(p), -np.sin(p)])


@pytest.mark.parametrize("yaw, pitch", [(0.0, 0.0), (10.0, 0.0), (0.0, -7.0), (12.0, 5.0)])
def test_flat_and_tilted_wall_ranges_within_1mm(yaw, pitch):
    point = [1.5, 0.0, 1.2]
    scenario = Scenario(wall=Wall(surface_point=point, yaw_deg=yaw, pitch_deg=pitch))
    ranges, beams = radar_readings(scenario)
    expected = [plane_range(X, point, normal_from_angles(yaw, pitch)) for X in beams]
    if yaw == pitch == 0.0:
        # Level tool with its disc face at x = 1.43 (q0 to 7 decimals), radars 0.05 m
        # behind it: 1.5 - 1.38 = 0.12 m for every beam.
        np.testing.assert_allclose(expected, 0.12, atol=1e-6)
    np.testing.assert_allclose(ranges, expected, atol=1e-3)


def test_cylinder_wall_ranges_within_1mm():
    radius, point = 1.0, np.array([1.5, 0.0, 1.2])
    scenario = Scenario(wall=Wall(shape="cylinder", surface_point=list(point), radius=radius))
    ranges, beams = radar_readings(scenario)
    centre = point + [radius, 0, 0]
    for r, X in zip(ranges, beams):
        o, d = X.translation(), X.rotation().matrix()[:, 0]
        # Horizontal beam towards a vertical cylinder: solve |(o + t d - c)_xy| = R, first root.
        oc = (o - centre)[:2]
        b, c = np.dot(d[:2], oc), np.dot(oc, oc) - radius**2
        t = -b - np.sqrt(b * b - c)
        assert r == pytest.approx(t, abs=1e-3)
    # Beams off the axis by 0.085 m travel further: sqrt(1 - 0.085^2) = 0.99638.
    assert ranges[0] == pytest.approx(0.12 + radius * (1 - np.sqrt(1 - 0.085**2)), abs=1e-3)


def test_no_return_beyond_max_range():
    scenario = Scenario(wall=Wall(surface_point=[1.5, 0.0, 1.2]),
                        sensors=Sensors(radars=Radars(max_range=0.11)))
    ranges, _ = radar_readings(scenario)
    assert np.all(ranges == NO_RETURN)


def test_noise_never_reads_past_the_maximum_range():
    # The wall 0.12 m down every beam (the unactuated arm sags by a few mm over the ten
    # samples), the range 0.1205 m, 1 mm of noise: many readings would land past the range;
    # they read no return instead.
    limit = 0.1205
    scenario = Scenario(wall=Wall(surface_point=[1.5, 0.0, 1.2]),
                        sensors=Sensors(radars=Radars(max_range=limit, noise_std=1e-3)))
    world = build_world(scenario)
    simulator = Simulator(world)
    context = simulator.get_mutable_context()
    plant = world_plant(world)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), scenario.arm.q0)
    world.GetInputPort("actuation").FixValue(context, np.zeros(6))
    world.GetInputPort("disc_torque").FixValue(context, [0.0])
    readings = []
    for k in range(10):  # the first ten samples, 10 ms apart
        simulator.AdvanceTo(k * scenario.sensors.radars.sample_period + 1e-4)
        readings.append(world.GetOutputPort("ranges").Eval(context).copy())
    readings = np.array(readings)
    finite = np.isfinite(readings)
    assert np.all(readings[finite] <= limit) and np.all(readings[~finite] == NO_RETURN)
    assert 0 < np.sum(~finite) < readings.size  # both kinds were drawn


def test_no_return_when_beam_misses_the_wall():
    # A 0.2 m wide wall centred 0.185 m to the side: beams at y = +0.085 hit it, beams at
    # y = -0.085 pass beside it.
    scenario = Scenario(wall=Wall(surface_point=[1.5, 0.185, 1.2], width=0.2))
    ranges, _ = radar_readings(scenario)
    np.testing.assert_allclose(ranges[[1, 2]], 0.12, atol=1e-3)
    assert ranges[0] == NO_RETURN and ranges[3] == NO_RETURN


@pytest.mark.parametrize("feature, far", [("step", 0.12 + 0.005), ("hole", NO_RETURN),
                                          ("edge", NO_RETURN)])
def test_wall_features_seen_along_the_beams(feature, far):
    # Radars 2 and 3 (y = +0.085) look past the feature, radars 1 and 4 (y = -0.085) at
    # the plain wall 0.12 m ahead. The step and the edge start at y = 0; the hole is
    # 0.19 m square centred at y = 0.1 (y from 0.005 to 0.195, z within +-0.095 of the
    # tool's height), so beams 2 and 3 pass through the wall's 0.2 m and meet nothing.
    wall = Wall(surface_point=[1.5, 0.0, 1.2], feature=feature,
                feature_y=0.1 if feature == "hole" else 0.0, hole_size=0.19, step_depth=0.005)
    ranges, _ = radar_readings(Scenario(wall=wall))
    np.testing.assert_allclose(ranges[[0, 3]], 0.12, atol=1e-3)
    if far == NO_RETURN:
        assert ranges[1] == NO_RETURN and ranges[2] == NO_RETURN
    else:
        np.testing.assert_allclose(ranges[[1, 2]], far, atol=1e-3)

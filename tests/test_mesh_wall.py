"""Mesh walls: the disc's backing pad presses like the compliant box, the radars and the
true normal on the wavy wall against the analytic surface, bad mesh files."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from rigs import pressed_world

from grinding.model.robot import RADAR_FRAMES, TCP_FRAME
from grinding.plant.wall import WallSurface
from grinding.plant.wall_mesh import WallMesh, grid_triangles, write_obj
from grinding.plant.world import build_world, world_plant
from grinding.scenario import ScenarioError, Scenario, Wall, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "grinding" / "scenarios"
AMPLITUDE, WAVELENGTH = 0.005, 0.3
"""The wavy wall of scripts/make_walls.py: x_S = a sin(k y_S) sin(k z_S)."""
K = 2 * np.pi / WAVELENGTH
GRID = 0.02
"""m, its grid: a triangle's longest edge is the cell's diagonal."""
SAG = (np.sqrt(2) * GRID) ** 2 * AMPLITUDE * K**2 / 8
"""m, the chord's largest sag on it, h^2 kappa / 8 (0.21 mm): how far the mesh can be
from the surface it samples."""


def flat_obj(path: Path, half=0.3, step=0.05) -> Path:
    """A flat square mesh facing -x (the arm), in the surface frame, as an OBJ."""
    n = int(round(2 * half / step)) + 1
    s = np.linspace(-half, half, n)
    Y, Z = np.meshgrid(s, s, indexing="ij")
    return write_obj(path, np.c_[np.zeros(n * n), Y.ravel(), Z.ravel()],
                     grid_triangles(n, n))


def penetration_mm(scenario, force):
    """How far the disc face sinks behind the surface point when pushed with ``force``."""
    simulator, world, context = pressed_world(scenario, force, 0.8)
    plant = world_plant(world)
    x = plant.GetFrameByName(TCP_FRAME).CalcPoseInWorld(
        plant.GetMyContextFromRoot(simulator.get_context())).translation()[0]
    f = world.GetOutputPort("f_norm").Eval(context)[0]
    assert f == pytest.approx(force, rel=0.01)
    return 1e3 * (x - scenario.wall.surface_point[0])


def test_the_pad_on_a_rigid_mesh_presses_like_the_compliant_box(tmp_path):
    # The disc face at x = 1.43 m, the surface 0.5 mm ahead. The box: 8e6 Pa/m over the
    # 180 mm disc, 2.04e5 N/m (its face a polygon 0.8 % smaller than the circle); the
    # mesh wall: the same field in the 20 mm pad, which falls to zero at the pad's rim:
    # sunk delta deep it loses a ring delta wide there, 2 delta / R of the face.
    point = [1.4305, 0.0, 1.2]
    box = Scenario(wall=Wall(surface_point=point))
    mesh = Scenario(wall=Wall(shape="mesh", surface_point=point,
                              mesh_file=str(flat_obj(tmp_path / "flat.obj"))))
    k_disc = box.contact.pressure_stiffness * np.pi * 0.09**2 / 1e3  # N/mm
    for force in (40.0, 90.0):
        on_box, on_mesh = penetration_mm(box, force), penetration_mm(mesh, force)
        assert force / on_box == pytest.approx(k_disc, rel=0.01)
        assert 1.0 <= on_mesh / on_box <= 1.0 + 2 * on_box / 90.0


def wavy_world():
    scenario = load_scenario(SCENARIOS / "wavy_wall.yaml")
    world = build_world(scenario)
    return scenario, world


def surface_x(y, z):
    """x_S of the wavy surface at (y_S, z_S)."""
    return AMPLITUDE * np.sin(K * y) * np.sin(K * z)


def analytic_range(o_S, d_S, t_guess):
    """The first root of x(t) = surface_x(y(t), z(t)) along o + t d near t_guess
    (bisection on a bracket the 5 mm waves cannot leave)."""
    f = lambda t: o_S[0] + t * d_S[0] - surface_x(o_S[1] + t * d_S[1], o_S[2] + t * d_S[2])
    lo, hi = t_guess - 0.02, t_guess + 0.02
    assert f(lo) < 0 < f(hi)
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return (lo + hi) / 2


@pytest.mark.parametrize("dq", [np.zeros(6), [0.05, 0.0, 0.0, 0.0, 0.06, -0.04],
                                [-0.08, 0.03, 0.02, 0.3, -0.05, 0.08]])
def test_radars_on_the_wavy_wall_against_an_analytic_ray_cast(dq):
    scenario, world = wavy_world()
    context = world.CreateDefaultContext()
    plant = world_plant(world)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, np.asarray(scenario.arm.q0) + dq)
    Simulator(world, context).Initialize()  # the radars sample at initialization
    ranges = world.GetOutputPort("ranges").Eval(context)
    origin = np.asarray(scenario.wall.surface_point)  # S is W shifted there (no yaw/pitch)
    for r, name in zip(ranges, RADAR_FRAMES):
        X = plant.GetFrameByName(name).CalcPoseInWorld(plant_context)
        o, d = X.translation() - origin, X.rotation().matrix()[:, 0]
        expected = analytic_range(o, d, -o[0] / d[0])
        # The mesh is within its chord's sag of the surface; along a beam d_x ~ 1.
        assert r == pytest.approx(expected, abs=SAG / d[0])


def wavy_mesh(step, half=0.15):
    """The wavy surface on a square grid of ``step`` (m), as a WallMesh in S."""
    s = np.arange(-half, half + step / 2, step)
    Y, Z = np.meshgrid(s, s, indexing="ij")
    vertices = np.c_[surface_x(Y, Z).ravel(), Y.ravel(), Z.ravel()]
    return WallMesh(vertices, grid_triangles(len(s), len(s)))


def test_the_smooth_normal_converges_to_the_wavy_surfaces_at_second_order():
    # The flat triangles' normals err by ~h kappa / 2 (first order); the interpolated
    # vertex normals by O(h^2): halving the grid must cut the worst error about 4 times.
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.1, 0.1, size=(200, 2))

    def worst_deg(step):
        mesh, worst = wavy_mesh(step), {"smooth": 0.0, "flat": 0.0}
        for y, z in points:
            x = surface_x(y, z)
            t, i = mesh.ray_cast([x - 0.1, y, z], [1.0, 0.0, 0.0], 0.2)
            # Out of the wall: -grad of x - surface_x(y, z), normalized.
            g = -np.array([1.0, -AMPLITUDE * K * np.cos(K * y) * np.sin(K * z),
                           -AMPLITUDE * K * np.sin(K * y) * np.cos(K * z)])
            g /= np.linalg.norm(g)
            for name, n in (("smooth", mesh.smooth_normal(i, [x - 0.1 + t, y, z])),
                            ("flat", mesh.normals[i])):
                worst[name] = max(worst[name], np.degrees(np.arccos(min(1.0, n @ g))))
        return worst

    coarse, fine = worst_deg(0.02), worst_deg(0.01)
    assert coarse["smooth"] / fine["smooth"] > 3.0
    assert 1.5 < coarse["flat"] / fine["flat"] < 2.5
    assert coarse["smooth"] < coarse["flat"] / 2


def test_a_mesh_file_is_checked_when_loading(tmp_path):
    (tmp_path / "walls").mkdir()
    flat_obj(tmp_path / "walls" / "flat.obj")
    (tmp_path / "ok.yaml").write_text("wall: {shape: mesh, mesh_file: walls/flat.obj}\n")
    scenario = load_scenario(tmp_path / "ok.yaml")  # relative to the scenario's folder
    assert scenario.wall.mesh_file == str((tmp_path / "walls" / "flat.obj").resolve())
    for text, names in [
            ("wall: {shape: mesh, mesh_file: none.obj}", ["wall.mesh_file", "existing file"]),
            ("wall: {shape: mesh, mesh_file: walls/flat.stl}", ["wall.mesh_file", ".obj"]),
            ("wall: {shape: mesh}", ["wall.mesh_file", "an OBJ"]),
            ("wall: {shape: mesh, mesh_file: walls/flat.obj, mesh_units: furlong}",
             ["wall.mesh_units", "'mm'"]),
            ("wall: {mesh_file: walls/flat.obj}", ["wall.mesh_file", "'mesh'"])]:
        (tmp_path / "bad.yaml").write_text(text + "\n")
        with pytest.raises(ScenarioError) as error:
            load_scenario(tmp_path / "bad.yaml")
        for name in names:
            assert name in str(error.value)


def test_a_mesh_that_cannot_be_the_wall_is_refused_naming_the_field(tmp_path):
    flat = flat_obj(tmp_path / "flat.obj")
    inside_out = tmp_path / "inside_out.obj"
    lines = flat.read_text().splitlines()
    faces = [line.split() for line in lines if line.startswith("f ")]
    inside_out.write_text("\n".join([line for line in lines if line.startswith("v ")]
                                    + [f"f {a} {c} {b}" for _, a, b, c in faces]) + "\n")
    behind = tmp_path / "behind.obj"  # its surface 5 mm behind its origin
    behind.write_text(flat.read_text().replace("v 0.0000000 ", "v 0.0050000 "))
    garbage = tmp_path / "garbage.obj"
    garbage.write_text("this is not a mesh\n")
    for mesh, names in [(inside_out, ["wall.mesh_file", "counter-clockwise"]),
                        (behind, ["wall.surface_point", "on the mesh"]),
                        (garbage, ["wall.mesh_file", "triangle mesh"])]:
        wall = Wall(shape="mesh", mesh_file=str(mesh))
        with pytest.raises(ScenarioError) as error:
            WallSurface(wall)
        for name in names:
            assert name in str(error.value)


def test_mesh_units_scale_the_wall(tmp_path):
    # The same flat wall written in mm: scaled by 0.001 it is the metre wall.
    path = flat_obj(tmp_path / "flat_mm.obj", half=300.0, step=50.0)
    wall = Wall(shape="mesh", mesh_file=str(path), mesh_units="mm")
    mesh = WallSurface(wall).mesh
    t, _ = mesh.ray_cast(np.asarray(wall.surface_point) + [-0.1, 0.25, 0.25], [1, 0, 0], 1.0)
    assert t == pytest.approx(0.1, abs=1e-9)
    t, _ = mesh.ray_cast(np.asarray(wall.surface_point) + [-0.1, 0.35, 0.0], [1, 0, 0], 1.0)
    assert t == np.inf  # past the 0.3 m half-width


@pytest.mark.parametrize("name, beam, expected_m", [
    # Past the column's edge (y > 0.25 m) a beam along +x meets nothing of the wall.
    ("outside_corner", ([1.3, 0.3, 1.2], [1.0, 0.0, 0.0]), np.inf),
    # On the arris's 45 degree point: the circle of 10 mm about (1.51, 0.24).
    ("outside_corner", ([1.3, 0.24 + 0.01 / np.sqrt(2), 1.2], [1.0, 0.0, 0.0]),
     0.2 + 0.01 - 0.01 / np.sqrt(2)),
    # Into the window opening: its frame, 150 mm behind the wall.
    ("window_reveal", ([1.3, 0.3, 1.2], [1.0, 0.0, 0.0]), 0.35),
    # Along the wall towards the opening, 50 mm behind its face: the reveal at y = 0.14 m.
    ("window_reveal", ([1.55, -0.1, 1.2], [0.0, 1.0, 0.0]), 0.24),
])
def test_the_new_walls_are_where_make_walls_puts_them(name, beam, expected_m):
    wall = WallSurface(load_scenario(SCENARIOS / f"{name}.yaml").wall)
    t, i = wall.mesh.ray_cast(*(np.array(v, float) for v in beam), 1.0)
    if np.isinf(expected_m):
        assert i < 0
    else:
        assert t == pytest.approx(expected_m, abs=2e-4)  # the arris's chords: 2 mm long
        # Every face the beam meets from the air faces it (normals out of the wall).
        assert wall.mesh.normals[i] @ np.array(beam[1]) < 0

"""Writes the shipped mesh walls into scenarios/walls/ (Wavefront OBJ, metres).

    python scripts/make_walls.py [--out scenarios/walls]

Each wall is a surface in the surface frame S of ``grinding.scenario.Wall``: origin on the
surface (``wall.surface_point``), +x into the wall, y horizontal, z up; 1.2 m wide and
0.96 m high around the origin. Triangles wind counter-clockwise seen from the arm, so their
normals point out of the wall. The triangle size keeps the chord's sag (h^2 kappa / 8) at
~0.1-0.2 mm, under half the 0.44 mm the disc sinks at 90 N on a flat wall:

- ``wavy.obj``: plaster with 5 mm waves of 0.3 m wavelength in both directions,
  x = a sin(k y) sin(k z) (crest curvature a k^2 = 2.2 1/m), 20 mm grid;
- ``corner.obj``: an inside corner, the wall meeting a side wall at y = 0.25 m at 90 deg
  with a 50 mm fillet (7.9 mm segments), the side wall coming 0.4 m out towards the arm;
- ``pipe.obj``: a 110 mm pipe lying along the wall (horizontal, its axis 0.2 m below the
  origin), bedded on it with a 15 mm mortar fillet either side (48 segments round);
- ``outside_corner.obj``: a column's edge, the wall turning away from the arm at
  y = 0.25 m, 90 deg round a 10 mm arris (2 mm segments), the side face going 0.4 m back
  into the wall;
- ``window_reveal.obj``: a wall with a window opening 0.4 m wide and 0.6 m high
  (y 0.14-0.54 m, z -0.3-0.3 m), its reveals 150 mm deep to the window's frame (20 mm
  grid on the wall, the reveals and the frame as flat quads cut to the grid);
- ``dome.obj``: a doubly curved dome section of radius 1.5 m, convex towards the arm,
  x = R - sqrt(R^2 - y^2 - z^2), 20 mm grid (at 40 mm its facets showed in the removal map
  as a 40 mm ripple along the passes: they move the edge of the contact patch, where the
  disc spins fastest).
"""

import argparse
from pathlib import Path

import numpy as np

from grinding.plant.wall_mesh import grid_triangles, write_obj

HALF_WIDTH, HALF_HEIGHT = 0.6, 0.48
"""m: the walls span y in [-0.6, 0.6] and z in [-0.48, 0.48] of S (whole grid steps)."""


def heightfield(x_of, step: float):
    """Vertices (x(y, z), y, z) on a square grid of ``step`` and its triangles."""
    ys = np.linspace(-HALF_WIDTH, HALF_WIDTH, int(round(2 * HALF_WIDTH / step)) + 1)
    zs = np.linspace(-HALF_HEIGHT, HALF_HEIGHT, int(round(2 * HALF_HEIGHT / step)) + 1)
    Y, Z = np.meshgrid(ys, zs, indexing="ij")
    vertices = np.c_[x_of(Y, Z).ravel(), Y.ravel(), Z.ravel()]
    return vertices, grid_triangles(len(ys), len(zs))


def extrusion(profile_xy, axis: int, step: float):
    """The polyline ``profile_xy`` (k x 2: x and the coordinate not along ``axis``, which
    is 1 for y or 2 for z) swept along S's ``axis`` over the wall's extent.

    The triangles face the arm when the profile walks towards +y with the sweep along z,
    or towards -z with the sweep along y (either way the grid's two directions, crossed,
    point into the wall)."""
    half = HALF_HEIGHT if axis == 2 else HALF_WIDTH
    sweep = np.linspace(-half, half, int(round(2 * half / step)) + 1)
    P = np.asarray(profile_xy, float)
    k, m = len(P), len(sweep)
    vertices = np.zeros((k, m, 3))
    vertices[..., 0] = P[:, None, 0]
    vertices[..., 3 - axis] = P[:, None, 1]
    vertices[..., axis] = sweep[None, :]
    return vertices.reshape(-1, 3), grid_triangles(k, m)


def _arc(centre, radius, a0, a1, step):
    """Points on a circle in the profile plane from angle a0 to a1 (rad), at most ``step``
    apart, both ends included."""
    count = max(2, int(np.ceil(abs(a1 - a0) * radius / step)) + 1)
    a = np.linspace(a0, a1, count)
    return np.c_[centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)]


def _line(p0, p1, step):
    count = max(2, int(np.ceil(np.linalg.norm(np.subtract(p1, p0)) / step)) + 1)
    return np.linspace(p0, p1, count)


def _join(*pieces):
    """One polyline from pieces that each start where the last ended."""
    return np.vstack([pieces[0]] + [p[1:] for p in pieces[1:]])


def wavy(amplitude=0.005, wavelength=0.3, step=0.02):
    k = 2 * np.pi / wavelength
    return heightfield(lambda y, z: amplitude * np.sin(k * y) * np.sin(k * z), step)


def dome(radius=1.5, step=0.02):
    return heightfield(lambda y, z: radius - np.sqrt(radius**2 - y**2 - z**2), step)


def corner(y_corner=0.25, fillet=0.05, depth=0.4, step=0.04, arc_step=0.008):
    """Profile in (x, y), swept along z: the wall (x = 0) towards +y, the fillet (centre in
    the air at (-fillet, y_corner - fillet)), the side wall (y = y_corner) out to x = -depth."""
    centre = (-fillet, y_corner - fillet)
    profile = _join(_line((0.0, -HALF_WIDTH), (0.0, y_corner - fillet), step),
                    _arc(centre, fillet, 0.0, np.pi / 2, arc_step),
                    _line((-fillet, y_corner), (-depth, y_corner), step))
    return extrusion(profile, axis=2, step=step)


def pipe(radius=0.055, z_axis=-0.2, mortar=0.015, step=0.04, round_step=0.0072):
    """Profile in (x, z) walking down (-z), swept along y: the wall, the upper mortar
    fillet, the pipe's front (its axis at x = -radius: it touches the wall), the lower
    fillet, the wall. A fillet's centre is in the air at x = -mortar, tangent to the wall
    and to the pipe: (radius - mortar)^2 + dz^2 = (radius + mortar)^2."""
    dz = 2 * np.sqrt(radius * mortar)
    c_pipe = np.array([-radius, z_axis])
    pieces = [_line((0.0, HALF_HEIGHT), (0.0, z_axis + dz), step)]
    for sign in (1.0, -1.0):  # upper fillet, then (after the pipe) the lower one
        c_fillet = np.array([-mortar, z_axis + sign * dz])
        to_pipe = np.arctan2(*(c_pipe - c_fillet)[::-1])
        if sign > 0:
            pieces.append(_arc(c_fillet, mortar, 0.0, to_pipe, round_step))
            a_in = np.arctan2(*(c_fillet - c_pipe)[::-1])
        else:
            a_out = np.arctan2(*(c_fillet - c_pipe)[::-1]) + 2 * np.pi
            pieces.append(_arc(c_pipe, radius, a_in, a_out, round_step))
            pieces.append(_arc(c_fillet, mortar, to_pipe, 0.0, round_step))
    pieces.append(_line((0.0, z_axis - dz), (0.0, -HALF_HEIGHT), step))
    return extrusion(_join(*pieces), axis=1, step=step)


def outside_corner(y_edge=0.25, arris=0.01, depth=0.4, step=0.04, arc_step=0.002):
    """Profile in (x, y), swept along z: the wall (x = 0) towards +y, the arris (centre in
    the wall at (arris, y_edge - arris)), the side face (y = y_edge) back to x = depth."""
    centre = (arris, y_edge - arris)
    profile = _join(_line((0.0, -HALF_WIDTH), (0.0, y_edge - arris), step),
                    _arc(centre, arris, np.pi, np.pi / 2, arc_step),
                    _line((arris, y_edge), (depth, y_edge), step))
    return extrusion(profile, axis=2, step=step)


def window_reveal(y=(0.14, 0.54), z=(-0.3, 0.3), depth=0.15, step=0.02):
    """The wall x = 0 on a grid of ``step`` without the opening's cells, the four reveals
    from the opening's edge back to x = ``depth`` and the frame there, each a grid of the
    same step (the opening's edges on grid lines)."""
    ys = np.linspace(-HALF_WIDTH, HALF_WIDTH, int(round(2 * HALF_WIDTH / step)) + 1)
    zs = np.linspace(-HALF_HEIGHT, HALF_HEIGHT, int(round(2 * HALF_HEIGHT / step)) + 1)
    Y, Z = np.meshgrid(ys, zs, indexing="ij")
    vertices = [np.c_[np.zeros(Y.size), Y.ravel(), Z.ravel()]]
    triangles = grid_triangles(len(ys), len(zs))
    centres = np.c_[Y.ravel(), Z.ravel()][triangles].mean(axis=1)
    inside = ((centres[:, 0] > y[0]) & (centres[:, 0] < y[1])
              & (centres[:, 1] > z[0]) & (centres[:, 1] < z[1]))
    faces = [triangles[~inside]]
    count = Y.size

    def quad(corner, a, b):
        """A grid of ``step`` on the parallelogram corner + s a + t b (s, t in [0, 1]),
        wound as grid_triangles winds a grid along a, then b."""
        nonlocal count
        n = max(2, int(round(np.linalg.norm(a) / step)) + 1)
        m = max(2, int(round(np.linalg.norm(b) / step)) + 1)
        s, t = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, m), indexing="ij")
        vertices.append(corner + s.reshape(-1, 1) * a + t.reshape(-1, 1) * b)
        faces.append(grid_triangles(n, m) + count)
        count += n * m

    (y0, y1), (z0, z1), d = y, z, np.array([depth, 0.0, 0.0])
    dy, dz = np.array([0.0, y1 - y0, 0.0]), np.array([0.0, 0.0, z1 - z0])
    # Each reveal walks from the wall back into it, then along the opening's edge; the
    # frame along +y, then +z: their grids' first direction crossed with the second points
    # into the wall material, as the wall's own.
    quad(np.array([0.0, y0, z0]), dz, d)          # the reveal at y0, facing +y
    quad(np.array([0.0, y1, z0]), d, dz)          # at y1, facing -y
    quad(np.array([0.0, y0, z0]), d, dy)          # at z0 (the sill), facing +z
    quad(np.array([0.0, y0, z1]), dy, d)          # at z1 (the head), facing -z
    quad(np.array([depth, y0, z0]), dy, dz)       # the frame, facing the arm
    faces = np.vstack(faces)
    used, faces = np.unique(faces, return_inverse=True)  # the opening's vertices dropped
    return np.vstack(vertices)[used], faces.reshape(-1, 3)


WALLS = {"wavy": wavy, "corner": corner, "pipe": pipe, "dome": dome,
         "outside_corner": outside_corner, "window_reveal": window_reveal}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1]
                                             / "grinding" / "scenarios" / "walls"))
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, make in WALLS.items():
        vertices, triangles = make()
        write_obj(out / f"{name}.obj", vertices, triangles,
                  f"{name}.obj: written by scripts/make_walls.py (metres, surface frame S)")
        print(f"{out / name}.obj: {len(triangles)} triangles")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

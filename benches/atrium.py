#!/usr/bin/env python3
"""An atrium-like interior for the media benchmark (docs/benchmarks.md, "Media that cost what
they cover"): a hall 30 x 14 x 12 m with a floor, a ceiling and four walls as fine grids, two
storeys of columns in two rows, arches between them, and a gallery slab on each side at the
first floor: about 75,000 triangles, y up, in metres. Written to out/atrium/atrium.obj with
the four scenes of the benchmark beside it (no media; lens only; cloak only; both).

    python3 benches/atrium.py [OUT_DIR]      (default: out/atrium)
"""
import math
import os
import sys

out_dir = sys.argv[1] if len(sys.argv) > 1 else "out/atrium"
os.makedirs(out_dir, exist_ok=True)

verts = []
faces = []


def v(p):
    verts.append(p)
    return len(verts)  # OBJ indices start at 1


def quad(a, b, c, d):
    faces.append((a, b, c))
    faces.append((a, c, d))


def grid(origin, e1, e2, n1, n2):
    """A parallelogram origin + s e1 + t e2 cut into n1 x n2 quads."""
    idx = [[v(tuple(origin[k] + e1[k] * i / n1 + e2[k] * j / n2 for k in range(3)))
            for j in range(n2 + 1)] for i in range(n1 + 1)]
    for i in range(n1):
        for j in range(n2):
            quad(idx[i][j], idx[i + 1][j], idx[i + 1][j + 1], idx[i][j + 1])


def box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    p = [v((x, y, z)) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
    # p index = 4x + 2y + z
    for a, b, c, d in [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
                       (1, 5, 7, 3)]:
        quad(p[a], p[b], p[c], p[d])


def column(x, z, y0, y1, r, segs=48, rings=12):
    """A cylinder with a square base and capital."""
    box((x - 1.3 * r, y0, z - 1.3 * r), (x + 1.3 * r, y0 + 0.3, z + 1.3 * r))
    box((x - 1.3 * r, y1 - 0.3, z - 1.3 * r), (x + 1.3 * r, y1, z + 1.3 * r))
    ya, yb = y0 + 0.3, y1 - 0.3
    ring = [[v((x + r * math.cos(2 * math.pi * s / segs), ya + (yb - ya) * k / rings,
                z + r * math.sin(2 * math.pi * s / segs))) for s in range(segs)]
            for k in range(rings + 1)]
    for k in range(rings):
        for s in range(segs):
            t = (s + 1) % segs
            quad(ring[k][s], ring[k + 1][s], ring[k + 1][t], ring[k][t])


def arch(x0, x1, z, y, depth=0.5, thick=0.35, segs=24):
    """A semicircular arch from x0 to x1 springing at height y, in the plane z."""
    cx, rad = 0.5 * (x0 + x1), 0.5 * (x1 - x0)
    pts = []
    for s in range(segs + 1):
        a = math.pi * s / segs
        c, sn = math.cos(a), math.sin(a)
        pts.append([v((cx + (rad + dr) * c, y + (rad + dr) * sn, z + dz))
                    for dr in (0.0, thick) for dz in (-depth / 2, depth / 2)])
    # corners per section: 0 inner-front, 1 inner-back, 2 outer-front, 3 outer-back
    for s in range(segs):
        a, b = pts[s], pts[s + 1]
        for i, j in [(0, 1), (1, 3), (3, 2), (2, 0)]:
            quad(a[i], b[i], b[j], a[j])


L, W, H = 30.0, 14.0, 12.0
grid((-L / 2, 0, -W / 2), (L, 0, 0), (0, 0, W), 60, 28)         # floor
grid((-L / 2, H, -W / 2), (0, 0, W), (L, 0, 0), 28, 60)         # ceiling
grid((-L / 2, 0, -W / 2), (0, H, 0), (L, 0, 0), 24, 60)         # back wall (z = -W/2)
grid((-L / 2, 0, W / 2), (L, 0, 0), (0, H, 0), 60, 24)          # front wall
grid((-L / 2, 0, -W / 2), (0, 0, W), (0, H, 0), 28, 24)         # end walls
grid((L / 2, 0, -W / 2), (0, H, 0), (0, 0, W), 24, 28)
xs = [-12.0 + 24.0 * i / 9 for i in range(10)]
for z in (-4.0, 4.0):
    for y0, y1 in ((0.0, 5.0), (6.0, 10.5)):
        for x in xs:
            column(x, z, y0, y1, 0.35)
        for a, b in zip(xs, xs[1:]):
            arch(a + 0.45, b - 0.45, z, y1 - 0.3)
for z0, z1 in ((-7.0, -3.5), (3.5, 7.0)):                        # galleries
    box((-L / 2, 5.0, z0), (L / 2, 6.0, z1))
    box((-L / 2, 6.0, z1 - 0.2 if z0 < 0 else z0), (L / 2, 7.0, z1 if z0 < 0 else z0 + 0.2))

with open(os.path.join(out_dir, "atrium.obj"), "w") as f:
    f.write("# benches/atrium.py\n")
    for p in verts:
        f.write("v %.5f %.5f %.5f\n" % p)
    for a, b, c in faces:
        f.write("f %d %d %d\n" % (a, b, c))

HEAD = """# benches/atrium.py: the atrium with {what}.
[render]
width = 480
height = 270
spp = 8
max_depth = 5
seed = 1
integrator = "path"

[camera]
eye = [-14.0, 3.2, 1.5]
look_at = [6.0, 3.0, -0.5]
fov = 60.0

[[materials]]
name = "stone"
type = "diffuse"
reflectance = [0.6, 0.55, 0.5]

[[materials]]
name = "white"
type = "diffuse"
reflectance = 0.8

[[lights]]
type = "sphere"
center = [0.0, 9.0, 0.0]
radius = 0.6
radiance = 150.0

[[lights]]
type = "point"
position = [10.0, 3.0, 2.0]
intensity = 60.0

[[objects]]
type = "mesh"
name = "atrium"
file = "atrium.obj"
material = "stone"
"""
LENS = """
[[objects]]
type = "medium"
name = "lens"
medium = "luneburg"
center = [-4.0, 2.6, 0.8]
radius = 1.0
"""
CLOAK = """
# The hidden sphere, and the physical cloak around it.
[[objects]]
type = "sphere"
name = "hidden"
center = [2.0, 2.6, -0.6]
radius = 0.5
material = "white"

[[objects]]
type = "medium"
name = "cloak"
medium = "pendry-cloak"
center = [2.0, 2.6, -0.6]
inner_radius = 0.55
outer_radius = 1.1
"""
for name, what, extra in [("none", "no media", ""), ("lens", "a Luneburg lens", LENS),
                          ("cloak", "a cloak hiding a sphere", CLOAK),
                          ("both", "the lens and the cloak", LENS + CLOAK)]:
    with open(os.path.join(out_dir, name + ".toml"), "w") as f:
        f.write(HEAD.format(what=what) + extra)
print("%d vertices, %d triangles in %s" % (len(verts), len(faces), out_dir))

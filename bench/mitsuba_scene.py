"""The matched metarender / Mitsuba 3 scenes of issue 11, and the image error between renders.

    python bench/mitsuba_scene.py write OUT_DIR --mesh killeroo|dragon [--res N]
    python bench/mitsuba_scene.py rmse IMAGE REFERENCE

`write` puts `metarender.toml` and `mitsuba.xml` into OUT_DIR: the mesh (diffuse 0.7), a
ground quad (diffuse 0.5), a small sphere light, a constant environment of 0.25, 64 spp at
N x N (default 512), the Killeroo room's camera. metarender's 4 bounces are Mitsuba's
`max_depth` 5 (Mitsuba counts the camera segment). Both sample pixels uniformly over the
pixel square (box filter of radius 0.5, pixel centres at +0.5) with row 0 at the top; the
sample count and the sampler are left to the command line (`--spp`; Mitsuba `-D spp=..
-D sampler=..`). `rmse` prints the RMSE of two EXR images over all pixels and channels, and
their means. Needs numpy, and Mitsuba (for its EXR reader).
"""

import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent

# The Killeroo room (scenes/killeroo.toml): camera, light and floor height.
EYE = (396.735, 54.786, 30.0)
LOOK_AT = (-5.491, 62.760, -110.0)
UP = (0.0, 0.0, 1.0)
FOV = 39.0
LIGHT_CENTER = (150.0, 120.0, 20.0)
LIGHT_RADIUS = 3.0
LIGHT_RADIANCE = 2000.0
FLOOR_Z = -140.0

# Each mesh with its placement, as metarender transform steps (pbrt's order: the last step is
# applied to the object first).
MESHES = {
    # pbrt's Loop-1 Killeroo: 33,264 triangles, no vertex normals (flat shading in both).
    "killeroo": (
        REPO / "meshio/tests/data/killeroo-loop1.obj",
        [("scale", 0.5), ("rotate", (-60.0, 0.0, 0.0, 1.0)), ("translate", (100.0, 200.0, -140.0))],
    ),
    # The Stanford dragon, 871,414 triangles (shared test data, not in the repository).
    "dragon": (
        REPO.parent.parent / "shared/data/stanford-dragon.obj",
        [
            ("translate", (0.0, 60.0, -140.0)),
            ("rotate", (90.0, 1.0, 0.0, 0.0)),
            ("scale", 1000.0),
            ("translate", (0.0, -0.0527, 0.0)),
        ],
    ),
}


def step_matrix(kind, value):
    """The 4x4 matrix of one transform step (pbrt's Scale, Rotate, Translate)."""
    m = np.eye(4)
    if kind == "scale":
        m[:3, :3] *= value
    elif kind == "translate":
        m[:3, 3] = value
    else:
        angle, *axis = value
        a = np.array(axis) / np.linalg.norm(axis)
        c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        m[:3, :3] = c * np.eye(3) + s * k + (1 - c) * np.outer(a, a)
    return m


def toml_step(kind, value):
    v = list(value) if isinstance(value, tuple) else value
    return "{ %s = %s }" % (kind, v)


def write(out, mesh, res):
    path, steps = MESHES[mesh]
    if not path.is_file():
        sys.exit(f"error: {path}: no such mesh")
    world_from_object = np.eye(4)
    for kind, value in steps:
        world_from_object = world_from_object @ step_matrix(kind, value)
    out.mkdir(parents=True, exist_ok=True)
    transform = ", ".join(toml_step(k, v) for k, v in steps)
    (out / "metarender.toml").write_text(f"""# Written by bench/mitsuba_scene.py: the issue-11 scene matched with mitsuba.xml.
[render]
width = {res}
height = {res}
spp = 64
max_depth = 4
seed = 1
integrator = "path"

[camera]
eye = {list(EYE)}
look_at = {list(LOOK_AT)}
up = {list(UP)}
fov = {FOV}

[[materials]]
name = "mesh"
type = "diffuse"
reflectance = [0.7, 0.7, 0.7]

[[materials]]
name = "ground"
type = "diffuse"
reflectance = [0.5, 0.5, 0.5]

[[lights]]
type = "sphere"
center = {list(LIGHT_CENTER)}
radius = {LIGHT_RADIUS}
radiance = {LIGHT_RADIANCE}

[[lights]]
type = "environment"
radiance = 0.25

[[objects]]
type = "quad"
name = "ground"
corner = [-1000.0, -1000.0, {FLOOR_Z}]
edge1 = [2000.0, 0.0, 0.0]
edge2 = [0.0, 2000.0, 0.0]
material = "ground"

[[objects]]
type = "mesh"
name = "{mesh}"
file = "{path}"
material = "mesh"
transform = [{transform}]
""")
    matrix = " ".join(f"{x:.9g}" for x in world_from_object.flatten())
    vec = lambda v: ", ".join(str(x) for x in v)
    (out / "mitsuba.xml").write_text(f"""<!-- Written by bench/mitsuba_scene.py: the issue-11 scene matched with metarender.toml. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="sampler" value="independent"/>
    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="{FOV}"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="{vec(EYE)}" target="{vec(LOOK_AT)}" up="{vec(UP)}"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
            <integer name="seed" value="1"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="{res}"/>
            <integer name="height" value="{res}"/>
            <rfilter type="box"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>
    <emitter type="constant">
        <rgb name="radiance" value="0.25"/>
    </emitter>
    <shape type="sphere">
        <point name="center" value="{vec(LIGHT_CENTER)}"/>
        <float name="radius" value="{LIGHT_RADIUS}"/>
        <emitter type="area">
            <rgb name="radiance" value="{LIGHT_RADIANCE}"/>
        </emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="1000, 1000, 1"/>
            <translate value="0, 0, {FLOOR_Z}"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="{path}"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <matrix value="{matrix}"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf>
        </bsdf>
    </shape>
</scene>
""")


def load(path):
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    bmp = mi.Bitmap(str(path)).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32)
    return np.array(bmp, dtype=np.float64)


def main(argv):
    if len(argv) >= 2 and argv[0] == "write":
        mesh = argv[argv.index("--mesh") + 1] if "--mesh" in argv else "killeroo"
        res = int(argv[argv.index("--res") + 1]) if "--res" in argv else 512
        write(Path(argv[1]), mesh, res)
    elif len(argv) == 3 and argv[0] == "rmse":
        a, b = load(argv[1]), load(argv[2])
        rmse = math.sqrt(((a - b) ** 2).mean())
        print(f"rmse {rmse:.5f} mean {a.mean():.4f} reference mean {b.mean():.4f}")
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])

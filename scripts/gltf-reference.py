"""Renders a glTF 2.0 file with Blender's Cycles: the independent references of
tests/it/gltf_reference.rs (tests/data/gltf-references/README.md names them and the command).

    python scripts/gltf-reference.py IN.gltf OUT.exr --eye X Y Z --look-at X Y Z --fov DEG
        [--res 128] [--spp 1024] [--depth 5]

Run with a Python that has Blender as a module (`pip install bpy==4.2.*`, Python 3.11). The
scene is the file as Blender's own glTF importer reads it (its materials become Principled
BSDFs), under a uniform white sky of radiance 1, seen by a pinhole camera at `--eye` looking at
`--look-at` with +y up and a vertical field of view of `--fov` degrees; all in glTF's
coordinates (y up), as metarender's `[camera]` of an imported glTF has them. The image is
linear Rec. 709 (sRGB primaries), box-filtered, with at most `--depth` bounces, no denoising.
"""

import argparse
import math
import sys

import bpy
import mathutils


def args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("gltf")
    p.add_argument("out")
    p.add_argument("--eye", type=float, nargs=3, required=True)
    p.add_argument("--look-at", type=float, nargs=3, required=True)
    p.add_argument("--fov", type=float, required=True)
    p.add_argument("--res", type=int, default=128)
    p.add_argument("--spp", type=int, default=1024)
    p.add_argument("--depth", type=int, default=5)
    return p.parse_args()


def blender(v):
    """glTF's y-up coordinates in Blender's z-up ones, as its glTF importer converts them."""
    x, y, z = v
    return mathutils.Vector((x, -z, y))


def main():
    a = args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=a.gltf)
    scene = bpy.context.scene
    # Only the file's meshes: its own cameras and lights are not the comparison's.
    for o in list(scene.objects):
        if o.type in {"CAMERA", "LIGHT"}:
            bpy.data.objects.remove(o)

    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    cam.data.sensor_fit = "VERTICAL"
    cam.data.angle_y = math.radians(a.fov)
    eye, look = blender(a.eye), blender(a.look_at)
    cam.location = eye
    # Blender clips at 0.1 and 100 by default; the assets' units are their own.
    distance = (look - eye).length
    cam.data.clip_start, cam.data.clip_end = 1e-3 * distance, 1e4 * distance
    cam.rotation_euler = (look - eye).to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(cam)
    scene.camera = cam

    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    bg.inputs["Strength"].default_value = 1.0
    scene.world = world

    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = a.spp
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False
    scene.cycles.pixel_filter_type = "BOX"
    scene.cycles.max_bounces = a.depth
    for kind in ("diffuse", "glossy", "transmission", "volume", "transparent_max"):
        setattr(scene.cycles, f"{kind}_bounces" if kind != "transparent_max" else kind, a.depth)
    scene.cycles.seed = 1
    scene.render.resolution_x = scene.render.resolution_y = a.res
    scene.render.resolution_percentage = 100
    scene.render.threads_mode = "FIXED"
    scene.render.threads = 2
    scene.view_settings.view_transform = "Standard"
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.exr_codec = "ZIP"
    scene.render.filepath = a.out
    bpy.ops.render.render(write_still=True)
    print(f"gltf-reference.py: wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()

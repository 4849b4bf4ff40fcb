"""The RGB complex indices (η, k) of pbrt-v4's named metals, as src/scene/pbrt/spectra.rs has
them: per channel, the index whose Fresnel reflectance best matches (least squares over nine
angles of incidence, 0° to 87°) the linear-sRGB reflectance that pbrt-v4 itself renders for the
metal: a smooth conductor plane under a white sky (`rgb L [1 1 1]`), seen at each angle.

    PBRT=/path/to/pbrt python3 scripts/pbrt-metals.py

Needs numpy and OpenEXR (`pip install numpy OpenEXR`). Prints one Rust table row per index.
A channel pbrt-v4 renders above 1 (gold's red: 1.02, an sRGB value outside the gamut of
reflectances) is fitted to 0.9999.
"""

import math
import os
import subprocess
import sys
import tempfile

import numpy as np
import OpenEXR
import Imath

METALS = ["Ag", "Al", "Au", "Cu", "CuZn"]
ANGLES = [0, 20, 40, 55, 65, 72, 78, 83, 87]


def scene(metal, angle):
    a = math.radians(angle)
    eye = f"{10 * math.sin(a):.6f} 0 {10 * math.cos(a):.6f}"
    up = "0 0 1" if angle > 0 else "0 1 0"
    return f"""LookAt {eye}  0 0 0  {up}
Camera "perspective" "float fov" 0.5
Film "rgb" "integer xresolution" 4 "integer yresolution" 4 "string filename" "x.exr"
Sampler "zsobol" "integer pixelsamples" 16
PixelFilter "box"
Integrator "path" "integer maxdepth" 1
WorldBegin
LightSource "infinite" "rgb L" [1 1 1]
Material "conductor" "spectrum eta" "metal-{metal}-eta" "spectrum k" "metal-{metal}-k"
    "float roughness" 0
Shape "trianglemesh" "point3 P" [ -100 -100 0  100 -100 0  100 100 0  -100 100 0 ]
    "integer indices" [ 0 1 2  0 2 3 ]
"""


def render(pbrt, text, work):
    path, out = os.path.join(work, "s.pbrt"), os.path.join(work, "s.exr")
    with open(path, "w") as f:
        f.write(text)
    subprocess.run([pbrt, "--nthreads", "2", "--outfile", out, path], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    exr = OpenEXR.InputFile(out)
    pt = Imath.PixelType(Imath.PixelType.FLOAT)
    return [float(np.frombuffer(exr.channel(c, pt), np.float32).mean()) for c in "RGB"]


def fresnel(cos, eta, k):
    """The unpolarised Fresnel reflectance of a conductor (src/render/microfacet.rs)."""
    sin2 = 1 - cos * cos
    e = eta + 1j * k
    cos_t = np.sqrt((e * e - sin2) / (e * e))
    parallel = (e * cos - cos_t) / (e * cos + cos_t)
    perpendicular = (cos - e * cos_t) / (cos + e * cos_t)
    return 0.5 * (abs(parallel) ** 2 + abs(perpendicular) ** 2)


def fit(cosines, target):
    """The (η, k) of least squared error over the angles: a grid, then a finer one."""
    def best(etas, ks):
        e, k = np.meshgrid(etas, ks, indexing="ij")
        err = sum((fresnel(c, e, k) - t) ** 2 for c, t in zip(cosines, target))
        i = np.unravel_index(np.argmin(err), err.shape)
        return e[i], k[i], math.sqrt(err[i] / len(target))
    e0, k0, _ = best(np.concatenate([np.linspace(0.01, 1, 200), np.linspace(1, 4, 301)]),
                     np.linspace(0, 12, 601))
    return best(np.linspace(max(e0 - 0.02, 1e-3), e0 + 0.02, 81),
                np.linspace(max(k0 - 0.04, 0), k0 + 0.04, 81))


def main():
    pbrt = os.environ.get("PBRT") or sys.exit("set PBRT to a pbrt-v4 binary")
    cosines = [math.cos(math.radians(a)) for a in ANGLES]
    with tempfile.TemporaryDirectory() as work:
        for metal in METALS:
            rgb = np.array([render(pbrt, scene(metal, a), work) for a in ANGLES])
            fits = [fit(cosines, np.minimum(rgb[:, c], 0.9999)) for c in range(3)]
            for part, j in (("eta", 0), ("k", 1)):
                values = ", ".join(f"{f[j]:.4f}" for f in fits)
                print(f'"metal-{metal}-{part}" => rgb({values}),')
            rms = ", ".join(f"{f[2]:.4f}" for f in fits)
            print(f"// {metal}: F(0) rendered {np.round(rgb[0], 3)}, fit rms {rms}",
                  file=sys.stderr)


if __name__ == "__main__":
    main()

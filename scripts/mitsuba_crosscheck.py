#!/usr/bin/env python3
"""Cross-check of the path tracer against Mitsuba 3 (scalar_rgb).

Scene both renderers can describe: a Lambertian sphere (reflectance 0.8) and a rough
conductor sphere (GGX alpha 0.16, Fresnel 1: glTF metal with base colour 1, roughness
0.4; Mitsuba roughconductor with material 'none'), lit only by an equirectangular
environment map from ../shared/envmaps (courtyard.exr by default), seen by the same
pinhole camera. satrender shades the dielectric sphere as Lambertian
(--lambertian-dielectrics) since Mitsuba's 'diffuse' has no specular layer, and
without path regularisation (--no-regularize), which Mitsuba's 'path' does not do.

Mitsuba's envmap looks up u = atan2(x, -z) / 2pi (mod 1): the map centre is behind
its -Z, half a turn from satrender's u = 0.5 + atan2(x, -z) / 2pi, so the Mitsuba
emitter is rotated 180 degrees about +Y to show the same sky.

Prints mean radiance of each sphere and of the whole image for both (and per RGB
channel), their ratios, and the RMSE between the images. Writes satrender.exr,
mitsuba.exr and sRGB PNG previews of both plus a difference heat map
(|satrender - mitsuba| luminance, scaled so 0.25 is white) into --out (default: a
fresh temporary folder). Needs: pip install mitsuba numpy; a release build (--bin, or
SATRENDER_BIN).

usage: scripts/mitsuba_crosscheck.py [--env NAME] [--spp N] [--size PX] [--bin PATH] [--out DIR]
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import lighting_scenes  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--env", default="courtyard.exr")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--bin", default=os.environ.get("SATRENDER_BIN", os.path.join(ROOT, "target/release/satrender")))
    ap.add_argument("--out", default=None, help="folder for the images (default: a new temporary folder)")
    a = ap.parse_args()
    env = os.path.join(ROOT, "..", "shared", "envmaps", a.env)
    if not os.path.exists(env):
        print(f"skipped: {env} not present")
        return 0
    try:
        import mitsuba as mi
        import numpy as np
    except ImportError as e:
        print(f"skipped: {e} (pip install mitsuba numpy)")
        return 0
    mi.set_variant("scalar_rgb")
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        tmp = a.out
    else:
        tmp = tempfile.mkdtemp(prefix="xcheck-")
    eye, yfov = (0.0, 0.0, 7.0), math.radians(30.0)
    gltf = os.path.join(tmp, "spheres.gltf")
    lighting_scenes.write_gltf(
        gltf,
        [((-1.1, 0, 0), 1.0, lighting_scenes.material((0.8, 0.8, 0.8), 0.0, 1.0)),
         ((1.1, 0, 0), 1.0, lighting_scenes.material((1, 1, 1), 1.0, 0.4))],
        camera=(eye, yfov, 0.0),
    )
    ours = os.path.join(tmp, "satrender.exr")
    cmd = [a.bin, "render", gltf, "-o", ours, "--width", str(a.size), "--height", str(a.size),
           "--env", env, "--integrator", "path", "--max-depth", "16", "--spp", str(a.spp),
           "--lambertian-dielectrics", "--background", "env", "--no-regularize", "-q"]
    subprocess.run(cmd, check=True)
    scene = mi.load_dict({
        "type": "scene",
        # Mitsuba's max_depth counts path vertices from the camera: 17 = 16 bounces.
        "integrator": {"type": "path", "max_depth": 17, "rr_depth": 5},
        "sensor": {
            "type": "perspective", "fov": math.degrees(yfov), "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(origin=list(eye), target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": a.size, "height": a.size, "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": a.spp},
        },
        "env": {"type": "envmap", "filename": env,
                "to_world": mi.ScalarTransform4f().rotate([0, 1, 0], 180.0)},
        "diffuse": {"type": "sphere", "center": [-1.1, 0, 0], "radius": 1.0,
                    "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.8, 0.8]}}},
        "metal": {"type": "sphere", "center": [1.1, 0, 0], "radius": 1.0,
                  "bsdf": {"type": "roughconductor", "distribution": "ggx", "alpha": 0.16, "material": "none"}},
    })
    img = np.array(mi.render(scene))[:, :, :3]
    theirs = os.path.join(tmp, "mitsuba.exr")
    mi.Bitmap(img).write(theirs)
    mine = np.array(mi.Bitmap(ours))[:, :, :3]
    # Sphere masks from the geometry (pixel centres whose camera ray hits a sphere).
    n = a.size
    t = math.tan(yfov / 2)
    ys, xs = np.mgrid[0:n, 0:n]
    dx = (2 * (xs + 0.5) / n - 1) * t
    dy = (1 - 2 * (ys + 0.5) / n) * t

    def mask(cx, r=1.0):
        # Ray o + s d with o = eye, d = (dx, dy, -1); solve |o + s d - c|^2 = r^2.
        ox, oz = eye[0] - cx, eye[2]
        A = dx * dx + dy * dy + 1
        B = 2 * (ox * dx - oz)
        C = ox * ox + oz * oz - r * r
        return B * B - 4 * A * C > 0

    print(f"env {a.env}, {n}x{n}, {a.spp} spp each")
    # "inner" rows leave out the silhouette ring (satrender's sphere is a 64 x 128 UV
    # tessellation, Mitsuba's is analytic); "background" is every pixel off both spheres.
    regions = (
        ("diffuse sphere", mask(-1.1)), ("  inner (r 0.9)", mask(-1.1, 0.9)),
        ("rough conductor", mask(1.1)), ("  inner (r 0.9)", mask(1.1, 0.9)),
        ("background", ~(mask(-1.1) | mask(1.1))), ("whole image", np.ones((n, n), bool)),
    )
    for name, m in regions:
        mo, mt = mine[m].mean(), img[m].mean()
        per = "  ".join(f"{c} {mine[m][:, k].mean() / img[m][:, k].mean():.4f}" for k, c in enumerate("RGB"))
        print(f"{name:16s} satrender {mo:.4f}  mitsuba {mt:.4f}  ratio {mo / mt:.4f}  ({per})")
    both = mask(-1.1) | mask(1.1)
    rmse = float(np.sqrt(((mine - img)[both] ** 2).mean()))
    print(f"RMSE over the spheres {rmse:.4f} (mean radiance there {img[both].mean():.4f}); images in {tmp}")
    write_previews(mi, np, tmp, mine, img)
    return 0


def write_previews(mi, np, folder, mine, theirs):
    """sRGB PNGs of both images (no exposure change) and a heat map of their difference."""
    for name, im in (("satrender", mine), ("mitsuba", theirs)):
        bmp = mi.Bitmap(np.ascontiguousarray(np.clip(im, 0, None), dtype=np.float32))
        bmp.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, True).write(os.path.join(folder, name + ".png"))
    lum = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
    d = np.abs((mine - theirs) @ lum) / 0.25
    heat = np.stack([np.clip(d * 3, 0, 1), np.clip(d * 3 - 1, 0, 1), np.clip(d * 3 - 2, 0, 1)], axis=-1)
    mi.Bitmap(np.ascontiguousarray(heat, dtype=np.float32)).convert(
        mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, False).write(os.path.join(folder, "difference.png"))


if __name__ == "__main__":
    sys.exit(main())

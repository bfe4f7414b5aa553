"""satrender against Blender's Cycles at equal error (issue 14's peer comparison).

Both renderers draw the same glTF scene from the same camera under the same lights
(satrender's default rig: a sun and a uniform sky), direct light only, box pixel
filter. Each is scored against its own high-sample reference (so the two need not
agree on shading details), with the same metric: the tone-mapped RMSE of
`satrender diff` (ACES-fitted curve, sRGB encoding). Cycles is rendered at 1, 2, 4,
... samples; the Cycles time at satrender's error is interpolated in log-log between
the two sample counts that bracket it, and divided by satrender's time.

Times: Cycles is the `bpy.ops.render.render` call (scene sync, BVH build, sampling;
the glTF import is not counted). satrender is its accelerator build, texture
preparation and render (from `-v`; decoding the file is not counted), the median of
three runs. A second comparison takes the sampling alone: satrender's render time
against Cycles' per-sample cost (a straight-line fit of time over sample count) times
the sample count at equal error. Both use the same number of threads.

Run it through scripts/cycles-compare.sh, which sets up Python 3.11 with `bpy`.
"""

import argparse
import json
import math
import os
import re
import resource
import statistics
import subprocess
import sys
import time


def satrender_times(log):
    """(accelerator build + texture preparation + render, render alone) in seconds,
    from a `-v` log."""
    build = float(re.search(r"built in ([0-9.]+) s", log).group(1))
    tex = float(re.search(r"textures prepared for \S+ in ([0-9.]+) s", log).group(1))
    render = float(re.search(r"rendered \S+ \(.*?\) in ([0-9.]+) s", log).group(1))
    return build + tex + render, render


def cpu_seconds(who):
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime


def run_satrender(binary, scene, out, size, threads, extra):
    """(prep + render seconds, render seconds, CPU seconds of the whole process)."""
    cmd = [binary, "render", scene, "-o", out, "--width", str(size), "--height", str(size),
           "--threads", str(threads), "-v"] + extra
    c0 = cpu_seconds(resource.RUSAGE_CHILDREN)
    log = subprocess.run(cmd, check=True, capture_output=True, text=True).stderr
    return satrender_times(log) + (cpu_seconds(resource.RUSAGE_CHILDREN) - c0,)


def tm_rmse(binary, ref, test):
    """Whole-frame tone-mapped RMSE from `satrender diff`."""
    out = subprocess.run([binary, "diff", ref, test], check=True, capture_output=True,
                         text=True).stdout
    return float(re.search(r"^tmRMSE\s+([0-9.eE+-]+)", out, re.M).group(1))


def gltf_to_blender(v):
    """glTF is +Y up; Blender's importer maps (x, y, z) to (x, -z, y)."""
    return (v[0], -v[2], v[1])


def setup_cycles(scene_path, camera, size, threads):
    import bpy
    from mathutils import Vector

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=scene_path)
    scene = bpy.context.scene
    # The camera satrender chose (`satrender info --json`: render_camera).
    cam_data = bpy.data.cameras.new("cam")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.angle_y = math.radians(camera["yfov_deg"])
    cam_data.clip_start = 1e-3
    cam = bpy.data.objects.new("cam", cam_data)
    scene.collection.objects.link(cam)
    cam.location = Vector(gltf_to_blender(camera["position"]))
    cam.rotation_mode = "QUATERNION"
    cam.rotation_quaternion = Vector(gltf_to_blender(camera["direction"])).to_track_quat("-Z", "Y")
    scene.camera = cam
    # satrender's default rig (src/shading/lights.rs, Lighting::default_rig): a sun of
    # 3 lux (irradiance 3 at normal incidence, colour (1, 0.97, 0.92)) shining from
    # (-0.5, 0.75, 0.45), and a uniform sky of radiance (0.30, 0.36, 0.45).
    sun_data = bpy.data.lights.new("sun", type="SUN")
    sun_data.energy = 3.0
    sun_data.color = (1.0, 0.97, 0.92)
    sun_data.angle = 0.0
    sun = bpy.data.objects.new("sun", sun_data)
    scene.collection.objects.link(sun)
    towards = Vector(gltf_to_blender((-0.5, 0.75, 0.45))).normalized()
    sun.rotation_mode = "QUATERNION"
    sun.rotation_quaternion = (-towards).to_track_quat("-Z", "Y")
    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs[0].default_value = (0.30, 0.36, 0.45, 1.0)
    bg.inputs[1].default_value = 1.0
    scene.world = world

    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.use_adaptive_sampling = False
    c.use_denoising = False
    # Direct light only, as satrender's default integrator.
    c.max_bounces = 0
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    scene.render.resolution_x = size
    scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGBA"
    return scene


def render_cycles(scene, spp, seed, out):
    import bpy

    scene.cycles.samples = spp
    scene.cycles.seed = seed
    scene.render.filepath = out
    t, c = time.perf_counter(), cpu_seconds(resource.RUSAGE_SELF)
    bpy.ops.render.render(write_still=True)
    return time.perf_counter() - t, cpu_seconds(resource.RUSAGE_SELF) - c


def equal_error_time(points, err):
    """Cycles time at error `err`, log-log interpolated over (spp, seconds, error)
    points sorted by spp; None when `err` is outside their range."""
    for (s0, t0, e0), (s1, t1, e1) in zip(points, points[1:]):
        if e1 <= err <= e0 and e0 > e1:
            f = (math.log(e0) - math.log(err)) / (math.log(e0) - math.log(e1))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0))), \
                math.exp(math.log(s0) + f * (math.log(s1) - math.log(s0)))
    return None


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--satrender", required=True)
    p.add_argument("--scene", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--size", type=int, default=800)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--ref-spp", type=int, default=1024)
    p.add_argument("--cycles-spp", default="1,2,4,8,16,32")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    info = json.loads(subprocess.run([a.satrender, "info", "--json", a.scene], check=True,
                                     capture_output=True, text=True).stdout)
    camera = dict(info["render_camera"])
    camera.setdefault("yfov_deg", 45.0)  # camera::choose::DEFAULT_YFOV_DEG
    if not info.get("default_lights", False):
        sys.exit("cycles_compare: the scene has its own lights; only the default rig is mirrored")

    s = lambda name: os.path.join(a.out, name)
    # References are kept between runs with the same settings (REUSE_REFS=1).
    reuse = os.environ.get("REUSE_REFS") == "1"
    tag = f"{a.size}-{a.ref_spp}"
    have = lambda f: reuse and os.path.exists(s(f"{f}.{tag}.exr"))
    if not have("sr-ref"):
        print(f"satrender reference ({a.ref_spp} spp, nearest)...", flush=True)
        run_satrender(a.satrender, a.scene, s(f"sr-ref.{tag}.exr"), a.size, a.threads,
                      ["--filter", "nearest", "--spp", str(a.ref_spp), "--seed", "7"])
    rows = []
    for label, extra in [("satrender default (1 bundle, adaptive AA)", []),
                         ("satrender --filter nearest --spp 16", ["--filter", "nearest", "--spp", "16"])]:
        times = [run_satrender(a.satrender, a.scene, s("sr-test.exr"), a.size, a.threads, extra)
                 for _ in range(3)]
        total = statistics.median(t[0] for t in times)
        render = statistics.median(t[1] for t in times)
        cpu = statistics.median(t[2] for t in times)
        err = tm_rmse(a.satrender, s(f"sr-ref.{tag}.exr"), s("sr-test.exr"))
        rows.append((label, total, render, cpu, err))
        print(f"{label}: {total:.3f} s ({render:.3f} s rendering, {cpu:.3f} CPU-s of the "
              f"process), tmRMSE {err:.5f}", flush=True)

    scene = setup_cycles(os.path.abspath(a.scene), camera, a.size, a.threads)
    if not have("cy-ref"):
        print(f"Cycles reference ({a.ref_spp} spp)...", flush=True)
        t_ref = render_cycles(scene, a.ref_spp, 7, s(f"cy-ref.{tag}.exr"))
        print(f"  {t_ref[0]:.1f} s", flush=True)
    points, cpu_points = [], []
    for spp in [int(x) for x in a.cycles_spp.split(",")]:
        t, c = render_cycles(scene, spp, 1, s(f"cy-{spp}.exr"))
        e = tm_rmse(a.satrender, s(f"cy-ref.{tag}.exr"), s(f"cy-{spp}.exr"))
        points.append((spp, t, e))
        cpu_points.append((spp, c, e))
        print(f"Cycles {spp} spp: {t:.3f} s ({c:.3f} CPU-s), tmRMSE {e:.5f}", flush=True)

    # Cycles' time as setup + per-sample cost (least squares over the sample counts),
    # so the sampling alone can be compared with satrender's render alone.
    n = len(points)
    ms, mt = sum(p[0] for p in points) / n, sum(p[1] for p in points) / n
    var = sum((p[0] - ms) ** 2 for p in points)
    per_spp = sum((p[0] - ms) * (p[1] - mt) for p in points) / var if var > 0 else float("nan")
    setup = mt - per_spp * ms

    print()
    print(f"Cycles fit: {setup:.3f} s setup + {per_spp:.4f} s per sample")
    print()
    print("| renderer | seconds (prep + render) | rendering only | tmRMSE | Cycles at that error "
          "| speed-up, all | speed-up, sampling only |")
    print("| --- | ---: | ---: | ---: | --- | ---: | ---: |")
    for label, t, r, _, e in rows:
        eq = equal_error_time(points, e)
        if eq is None:
            cy, ratio, ratio_r = "outside the measured Cycles range", "-", "-"
        else:
            cy = f"{eq[1]:.1f} spp, {eq[0]:.3f} s"
            ratio, ratio_r = f"{eq[0] / t:.2f}x", f"{per_spp * eq[1] / r:.2f}x"
        print(f"| {label} | {t:.3f} | {r:.3f} | {e:.5f} | {cy} | {ratio} | {ratio_r} |")
    for spp, t, e in points:
        print(f"| Cycles {spp} spp | {t:.3f} | {per_spp * spp:.3f} (fit) | {e:.5f} | | | |")
    # The same in CPU seconds (robust to other load on a shared machine): satrender's
    # whole process (file decoding included) against Cycles' render call.
    print()
    print("| renderer | CPU seconds | tmRMSE | Cycles CPU seconds at that error | speed-up |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for label, _, _, c, e in rows:
        eq = equal_error_time(cpu_points, e)
        cy, ratio = ("-", "-") if eq is None else (f"{eq[0]:.3f} ({eq[1]:.1f} spp)", f"{eq[0] / c:.2f}x")
        print(f"| {label} | {c:.3f} | {e:.5f} | {cy} | {ratio} |")
    for spp, c, e in cpu_points:
        print(f"| Cycles {spp} spp | {c:.3f} | {e:.5f} | | |")


if __name__ == "__main__":
    main()

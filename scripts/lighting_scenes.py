#!/usr/bin/env python3
"""Test scenes for the lighting checks (furnace, orientation, Mitsuba cross-check).

Writes, with the standard library only:
- glTF 2.0 files of smooth UV spheres (embedded base64 buffer, one material each),
- uncompressed Radiance .hdr environment maps (constant, or black with a bright patch).

Used by scripts/furnace.sh, scripts/orientation.sh and scripts/mitsuba_crosscheck.py.
"""
import base64
import json
import math
import struct
import sys


def uv_sphere(center, radius, stacks=64, slices=128):
    pos, nrm, idx = [], [], []
    for i in range(stacks + 1):
        th = math.pi * i / stacks
        for j in range(slices + 1):
            ph = 2 * math.pi * j / slices
            n = (math.sin(th) * math.cos(ph), math.cos(th), -math.sin(th) * math.sin(ph))
            pos.append(tuple(c + radius * k for c, k in zip(center, n)))
            nrm.append(n)
    w = slices + 1
    for i in range(stacks):
        for j in range(slices):
            a, b, c, d = i * w + j, i * w + j + 1, (i + 1) * w + j, (i + 1) * w + j + 1
            if i != 0:
                idx.append((a, c, b))
            if i + 1 != stacks:
                idx.append((b, c, d))
    return pos, nrm, idx


def write_gltf(path, spheres, camera=None):
    """spheres: list of (center, radius, material dict). camera: (eye, yfov, look_dir) or None."""
    buf = bytearray()
    views, accessors, meshes, nodes = [], [], [], []
    materials = []
    for s, (center, radius, mat) in enumerate(spheres):
        pos, nrm, idx = uv_sphere(center, radius)
        materials.append(mat)
        prim = {"material": s, "attributes": {}}
        for name, data, fmt, typ in (("POSITION", pos, "3f", "VEC3"), ("NORMAL", nrm, "3f", "VEC3")):
            off = len(buf)
            for v in data:
                buf += struct.pack("<" + fmt, *v)
            views.append({"buffer": 0, "byteOffset": off, "byteLength": len(buf) - off})
            acc = {"bufferView": len(views) - 1, "componentType": 5126, "count": len(data), "type": typ}
            if name == "POSITION":
                acc["min"] = [min(p[k] for p in pos) for k in range(3)]
                acc["max"] = [max(p[k] for p in pos) for k in range(3)]
            accessors.append(acc)
            prim["attributes"][name] = len(accessors) - 1
        off = len(buf)
        for t in idx:
            buf += struct.pack("<3I", *t)
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(buf) - off})
        accessors.append({"bufferView": len(views) - 1, "componentType": 5125, "count": 3 * len(idx), "type": "SCALAR"})
        prim["indices"] = len(accessors) - 1
        meshes.append({"primitives": [prim]})
        nodes.append({"mesh": s})
    doc = {
        "asset": {"version": "2.0", "generator": "satrender scripts/lighting_scenes.py"},
        "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(buf)).decode()}],
        "bufferViews": views,
        "accessors": accessors,
        "meshes": meshes,
        "materials": materials,
        "nodes": nodes,
        "scenes": [{"nodes": list(range(len(nodes)))}],
        "scene": 0,
    }
    used = sorted({name for m in materials for name in m.get("extensions", {})})
    if used:
        doc["extensionsUsed"] = used
    if camera is not None:
        eye, yfov, yaw_deg = camera
        # glTF cameras look down local -Z; rotate about +Y by yaw (90: looking along -X... see below).
        a = math.radians(yaw_deg) / 2
        doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": yfov, "znear": 0.01, "aspectRatio": 1.0}}]
        doc["nodes"].append({"camera": 0, "translation": list(eye), "rotation": [0, math.sin(a), 0, math.cos(a)]})
        doc["scenes"][0]["nodes"].append(len(doc["nodes"]) - 1)
    with open(path, "w") as f:
        json.dump(doc, f)


def rgbe(r, g, b):
    m = max(r, g, b)
    if m < 1e-32:
        return bytes((0, 0, 0, 0))
    e = math.frexp(m)[1]
    s = 256.0 / (2.0 ** e)
    return bytes((int(r * s), int(g * s), int(b * s), e + 128))


def write_hdr(path, width, height, texel):
    """texel(u, v) -> (r, g, b) at texel centres; rows top to bottom."""
    with open(path, "wb") as f:
        f.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n")
        f.write(f"-Y {height} +X {width}\n".encode())
        for j in range(height):
            row = bytearray()
            for i in range(width):
                row += rgbe(*texel((i + 0.5) / width, (j + 0.5) / height))
            f.write(bytes(row))


def material(base, metallic, roughness):
    return {"pbrMetallicRoughness": {"baseColorFactor": list(base) + [1.0], "metallicFactor": metallic, "roughnessFactor": roughness}}


if __name__ == "__main__":
    what, out = sys.argv[1], sys.argv[2]
    if what == "furnace-sphere":
        write_gltf(out, [((0, 0, 0), 1.0, material((1, 1, 1), 0.0, 0.5))])
    elif what == "furnace-sphere-layered":
        # The furnace sphere under a white sheen and a full clear coat (KHR_materials_sheen,
        # KHR_materials_clearcoat): the layers may only remove energy.
        m = material((1, 1, 1), 0.0, 0.5)
        m["extensions"] = {
            "KHR_materials_sheen": {"sheenColorFactor": [1.0, 1.0, 1.0], "sheenRoughnessFactor": 0.5},
            "KHR_materials_clearcoat": {"clearcoatFactor": 1.0, "clearcoatRoughnessFactor": 0.2},
        }
        write_gltf(out, [((0, 0, 0), 1.0, m)])
    elif what == "constant-env":
        write_hdr(out, 64, 32, lambda u, v: (1.0, 1.0, 1.0))
    elif what == "patch-env":
        # Black, with a bright patch around +X (u = 0.75, v = 0.5) of half-width 0.03.
        write_hdr(out, 256, 128, lambda u, v: (50.0, 40.0, 30.0) if abs(u - 0.75) < 0.03 and abs(v - 0.5) < 0.06 else (0.0, 0.0, 0.0))
    elif what == "mirror-sphere":
        write_gltf(out, [((0, 0, 0), 1.0, material((1, 1, 1), 1.0, 0.0))])
    elif what == "crosscheck":
        write_gltf(out, [((-1.1, 0, 0), 1.0, material((0.8, 0.8, 0.8), 0.0, 1.0)), ((1.1, 0, 0), 1.0, material((1, 1, 1), 1.0, 0.4))])
    else:
        sys.exit(f"unknown scene {what}")

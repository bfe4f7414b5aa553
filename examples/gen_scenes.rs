//! Generates the test and demo scenes in `scenes/` as self-contained `.glb` files
//! (geometry, PNG textures and cameras in one binary buffer).
//!
//! Run `cargo run --example gen_scenes` from the crate root; the outputs are
//! committed, and `satrender render` without a scene embeds `scenes/default.glb`.
//! Everything is written with serde_json and our own GLB framing (glTF 2.0
//! specification, section 4.4: 12-byte header, a JSON chunk padded with spaces, a BIN
//! chunk padded with zeros).

use glam::{Quat, Vec3};
use serde_json::{json, Value};
use std::path::Path;

/// glTF sampler wrap constants.
const REPEAT: u32 = 10497;
const MIRRORED_REPEAT: u32 = 33648;
const CLAMP_TO_EDGE: u32 = 33071;

#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    buffer_views: Vec<Value>,
    accessors: Vec<Value>,
    images: Vec<Value>,
    samplers: Vec<Value>,
    textures: Vec<Value>,
    materials: Vec<Value>,
    meshes: Vec<Value>,
    nodes: Vec<Value>,
    cameras: Vec<Value>,
    lights: Vec<Value>,
}

/// A triangle mesh with normals and UVs.
struct MeshData {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    indices: Vec<u32>,
}

impl Builder {
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut v = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.buffer_views.push(v);
        self.buffer_views.len() - 1
    }

    fn floats<const N: usize>(&mut self, data: &[[f32; N]], kind: &str, bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(34962));
        let mut a = json!({
            "bufferView": view, "componentType": 5126, "count": data.len(), "type": kind
        });
        if bounds {
            let min: Vec<f32> =
                (0..N).map(|i| data.iter().map(|v| v[i]).fold(f32::INFINITY, f32::min)).collect();
            let max: Vec<f32> = (0..N)
                .map(|i| data.iter().map(|v| v[i]).fold(f32::NEG_INFINITY, f32::max))
                .collect();
            a["min"] = json!(min);
            a["max"] = json!(max);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn indices(&mut self, idx: &[u32]) -> usize {
        let bytes: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(34963));
        self.accessors.push(json!({
            "bufferView": view, "componentType": 5125, "count": idx.len(), "type": "SCALAR"
        }));
        self.accessors.len() - 1
    }

    /// Adds an RGB image as an embedded PNG and a texture using it with the given wrap modes.
    fn texture(&mut self, name: &str, img: &image::RgbImage, wrap_s: u32, wrap_t: u32) -> usize {
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .expect("PNG encoding of an in-memory image");
        let view = self.view(&png, None);
        self.images.push(json!({ "name": name, "bufferView": view, "mimeType": "image/png" }));
        self.samplers.push(json!({
            "magFilter": 9729, "minFilter": 9987, "wrapS": wrap_s, "wrapT": wrap_t
        }));
        self.textures.push(json!({
            "name": name, "source": self.images.len() - 1, "sampler": self.samplers.len() - 1
        }));
        self.textures.len() - 1
    }

    fn material(&mut self, name: &str, texture: usize, roughness: f32) -> usize {
        self.materials.push(json!({
            "name": name,
            "pbrMetallicRoughness": {
                "baseColorTexture": { "index": texture },
                "metallicFactor": 0.0,
                "roughnessFactor": roughness
            }
        }));
        self.materials.len() - 1
    }

    fn mesh_node(&mut self, name: &str, m: &MeshData, material: usize) -> usize {
        let pos = self.floats(&m.positions, "VEC3", true);
        let nrm = self.floats(&m.normals, "VEC3", false);
        let uv = self.floats(&m.uvs, "VEC2", false);
        let idx = self.indices(&m.indices);
        self.meshes.push(json!({
            "name": name,
            "primitives": [{
                "attributes": { "POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv },
                "indices": idx,
                "material": material
            }]
        }));
        self.nodes.push(json!({ "name": name, "mesh": self.meshes.len() - 1 }));
        self.nodes.len() - 1
    }

    /// A camera node at `eye` looking at `target` (glTF cameras look down -Z, +Y up).
    fn camera_node(&mut self, name: &str, camera: Value, eye: Vec3, target: Vec3) -> usize {
        let to_world = glam::camera::rh::view::look_at_mat4(eye, target, Vec3::Y).inverse();
        let (_, rot, _) = to_world.to_scale_rotation_translation();
        let rot: Quat = rot.normalize();
        self.cameras.push(camera);
        self.nodes.push(json!({
            "name": name,
            "camera": self.cameras.len() - 1,
            "translation": [eye.x, eye.y, eye.z],
            "rotation": [rot.x, rot.y, rot.z, rot.w]
        }));
        self.nodes.len() - 1
    }

    /// A `KHR_lights_punctual` point light node at `at` (`intensity` candela).
    fn point_light_node(&mut self, name: &str, at: Vec3, intensity: f32) -> usize {
        self.lights.push(json!({ "name": name, "type": "point", "intensity": intensity }));
        self.nodes.push(json!({
            "name": name,
            "translation": [at.x, at.y, at.z],
            "extensions": { "KHR_lights_punctual": { "light": self.lights.len() - 1 } }
        }));
        self.nodes.len() - 1
    }

    fn glb(mut self, roots: &[usize]) -> Vec<u8> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut doc = json!({
            "asset": { "version": "2.0", "generator": "satrender examples/gen_scenes.rs" },
            "scene": 0,
            "scenes": [{ "nodes": roots }],
            "nodes": self.nodes,
            "meshes": self.meshes,
            "materials": self.materials,
            "accessors": self.accessors,
            "bufferViews": self.buffer_views,
            "buffers": [{ "byteLength": self.bin.len() }]
        });
        if !self.lights.is_empty() {
            doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
            doc["extensions"] = json!({ "KHR_lights_punctual": { "lights": self.lights } });
        }
        for (key, list) in [
            ("images", self.images),
            ("samplers", self.samplers),
            ("textures", self.textures),
            ("cameras", self.cameras),
        ] {
            if !list.is_empty() {
                doc[key] = Value::Array(list);
            }
        }
        let mut json = serde_json::to_vec(&doc).expect("JSON of a serde_json value");
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let total = 12 + 8 + json.len() + 8 + self.bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        out.extend_from_slice(&(self.bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&self.bin);
        out
    }
}

/// A horizontal plane `y = 0` over `x0..x1`, `z0..z1` (front face up), UV = `(x, z) / tile`.
fn floor(x0: f32, x1: f32, z0: f32, z1: f32, tile: f32) -> MeshData {
    let p = [[x0, 0.0, z1], [x1, 0.0, z1], [x1, 0.0, z0], [x0, 0.0, z0]];
    MeshData {
        uvs: p.iter().map(|v| [v[0] / tile, v[2] / tile]).collect(),
        positions: p.to_vec(),
        normals: vec![[0.0, 1.0, 0.0]; 4],
        // Counter-clockwise seen from +Y.
        indices: vec![0, 1, 2, 0, 2, 3],
    }
}

/// A vertical quad in the plane `z = 0` facing +Z, from `lo` to `hi` (x, y), with the
/// given UVs at its top-left and bottom-right corners (glTF UV: v down).
fn wall(lo: [f32; 2], hi: [f32; 2], uv_top_left: [f32; 2], uv_bottom_right: [f32; 2]) -> MeshData {
    let ([x0, y0], [x1, y1]) = (lo, hi);
    let ([u0, v0], [u1, v1]) = (uv_top_left, uv_bottom_right);
    MeshData {
        positions: vec![[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[u0, v1], [u1, v1], [u1, v0], [u0, v0]],
        indices: vec![0, 1, 2, 0, 2, 3],
    }
}

/// An axis-aligned cube of half size `h` centred at `c`, each face mapped to the full texture.
fn cube(c: Vec3, h: f32) -> MeshData {
    let mut m = MeshData { positions: vec![], normals: vec![], uvs: vec![], indices: vec![] };
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            // Face frame: u to the right, v down, seen from outside.
            let up = if axis == 1 { Vec3::new(0.0, 0.0, -sign) } else { Vec3::Y };
            let right = up.cross(n);
            let base = m.positions.len() as u32;
            for (du, dv) in [(-1.0f32, 1.0f32), (1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                let p = c + (n + right * du + up * -dv) * h;
                m.positions.push(p.to_array());
                m.normals.push(n.to_array());
                m.uvs.push([(du + 1.0) * 0.5, (dv + 1.0) * 0.5]);
            }
            // Vertices go bottom-left, bottom-right, top-right, top-left: counter-clockwise
            // seen from outside.
            m.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    m
}

/// A `size x size` checkerboard texture of `checks x checks` squares of `a` and `b`.
fn checker(size: u32, checks: u32, a: u8, b: u8) -> image::RgbImage {
    let cell = size / checks;
    image::RgbImage::from_fn(size, size, |x, y| {
        let v = if (x / cell + y / cell).is_multiple_of(2) { a } else { b };
        image::Rgb([v, v, v])
    })
}

/// A colourful grid for the cube: hue by cell, dark grid lines, a light diagonal.
fn grid_texture(size: u32) -> image::RgbImage {
    let cells = 4;
    let cell = size / cells;
    image::RgbImage::from_fn(size, size, |x, y| {
        let (i, j) = (x / cell, y / cell);
        if x % cell < 2 || y % cell < 2 {
            return image::Rgb([20, 20, 30]);
        }
        if (x as i32 - y as i32).abs() < 2 {
            return image::Rgb([240, 240, 230]);
        }
        let hue = (i + j * cells) as f32 / (cells * cells) as f32;
        let rgb = hsv(hue, 0.65, 0.9);
        image::Rgb(rgb.map(|c| (c * 255.0) as u8))
    })
}

fn hsv(h: f32, s: f32, v: f32) -> [f32; 3] {
    let k = |n: f32| {
        let k = (n + h * 6.0) % 6.0;
        v - v * s * k.min(4.0 - k).clamp(0.0, 1.0)
    };
    [k(5.0), k(3.0), k(1.0)]
}

/// An asymmetric texture showing wrap modes: red along u, green along v, a dark "F".
fn wrap_texture(size: u32) -> image::RgbImage {
    image::RgbImage::from_fn(size, size, |x, y| {
        let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
        let f = (u > 0.25 && u < 0.35 && v > 0.2 && v < 0.8)
            || (v > 0.2 && v < 0.3 && u > 0.25 && u < 0.7)
            || (v > 0.45 && v < 0.55 && u > 0.25 && u < 0.6);
        if f {
            image::Rgb([15, 15, 60])
        } else {
            image::Rgb([(40.0 + 215.0 * u) as u8, (40.0 + 215.0 * v) as u8, 120])
        }
    })
}

fn perspective(yfov_deg: f32) -> Value {
    json!({ "type": "perspective", "perspective": { "yfov": yfov_deg.to_radians(), "znear": 0.05 } })
}

/// The checkerboard plane receding to the horizon: 64x64 texels of 8x8 black/white
/// checks, REPEAT-tiled every 2 m over a 400 m x 2 km plane.
fn checker_plane() -> Vec<u8> {
    let mut b = Builder::default();
    let tex = b.texture("checker", &checker(64, 8, 0, 255), REPEAT, REPEAT);
    let mat = b.material("checker", tex, 1.0);
    let plane = b.mesh_node("plane", &floor(-200.0, 200.0, -2000.0, 4.0, 2.0), mat);
    let cam = b.camera_node(
        "camera",
        perspective(50.0),
        Vec3::new(0.0, 1.5, 3.0),
        Vec3::new(0.0, 0.0, -8.0),
    );
    b.glb(&[plane, cam])
}

/// A textured unit cube seen from 60 m away (a few pixels wide at low resolution).
fn cube_far() -> Vec<u8> {
    let mut b = Builder::default();
    let tex = b.texture("grid", &grid_texture(256), REPEAT, REPEAT);
    let mat = b.material("grid", tex, 0.6);
    let cube = b.mesh_node("cube", &cube(Vec3::ZERO, 0.5), mat);
    let cam = b.camera_node("camera", perspective(8.0), Vec3::new(24.0, 18.0, 52.0), Vec3::ZERO);
    b.glb(&[cube, cam])
}

/// One plane per wrap mode (left to right: REPEAT, MIRRORED_REPEAT, CLAMP_TO_EDGE),
/// UVs from -1 to 2 so three periods show; an orthographic camera looks at them.
fn wrap_modes() -> Vec<u8> {
    let mut b = Builder::default();
    let img = wrap_texture(32);
    let mut roots = Vec::new();
    for (k, (name, wrap)) in
        [("repeat", REPEAT), ("mirrored_repeat", MIRRORED_REPEAT), ("clamp_to_edge", CLAMP_TO_EDGE)]
            .into_iter()
            .enumerate()
    {
        let tex = b.texture(name, &img, wrap, wrap);
        let mat = b.material(name, tex, 1.0);
        let x0 = -3.3 + 2.2 * k as f32;
        roots.push(b.mesh_node(
            name,
            &wall([x0, -1.0], [x0 + 2.0, 1.0], [-1.0, -1.0], [2.0, 2.0]),
            mat,
        ));
    }
    let ortho = json!({ "type": "orthographic",
        "orthographic": { "xmag": 3.5, "ymag": 1.2, "znear": 0.1, "zfar": 100.0 } });
    roots.push(b.camera_node("camera", ortho, Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO));
    b.glb(&roots)
}

/// The built-in default scene: a checkerboard floor to the horizon and a textured cube.
fn default_scene() -> Vec<u8> {
    let mut b = Builder::default();
    let floor_tex = b.texture("floor", &checker(64, 8, 40, 215), REPEAT, REPEAT);
    let floor_mat = b.material("floor", floor_tex, 0.9);
    let cube_tex = b.texture("grid", &grid_texture(256), REPEAT, REPEAT);
    let cube_mat = b.material("grid", cube_tex, 0.5);
    let fl = b.mesh_node("floor", &floor(-400.0, 400.0, -3000.0, 20.0, 1.0), floor_mat);
    let cu = b.mesh_node("cube", &cube(Vec3::new(0.0, 0.5, 0.0), 0.5), cube_mat);
    let cam = b.camera_node(
        "camera",
        perspective(40.0),
        Vec3::new(2.2, 1.6, 3.4),
        Vec3::new(-0.3, 0.45, -1.0),
    );
    b.glb(&[fl, cu, cam])
}

/// A UV sphere of radius `r` at the origin: `rings x segments` quads, u around (0 to
/// `tiles.0`), v from the north pole down (0 to `tiles.1`), so a REPEAT texture tiles.
fn sphere(r: f32, rings: u32, segments: u32, tiles: (f32, f32)) -> MeshData {
    let mut m = MeshData { positions: vec![], normals: vec![], uvs: vec![], indices: vec![] };
    for i in 0..=rings {
        let v = i as f32 / rings as f32;
        let theta = v * std::f32::consts::PI;
        for j in 0..=segments {
            let u = j as f32 / segments as f32;
            let phi = u * std::f32::consts::TAU;
            let n = [theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin()];
            m.positions.push(n.map(|c| c * r));
            m.normals.push(n);
            m.uvs.push([u * tiles.0, v * tiles.1]);
        }
    }
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b) = (i * row + j, (i + 1) * row + j);
            m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    m
}

/// A tangent-space normal map of bumps: the height field
/// `h = sin(2 pi k x) sin(2 pi k y)` (k bumps per side) turned into unit normals,
/// encoded as `n * 0.5 + 0.5` (glTF 2.0 section 3.9.3).
fn bump_normal_map(size: u32, k: f32, strength: f32) -> image::RgbImage {
    image::RgbImage::from_fn(size, size, |x, y| {
        let w = std::f32::consts::TAU * k / size as f32;
        let (fx, fy) = ((x as f32 + 0.5) * w, (y as f32 + 0.5) * w);
        // Slopes of the height field; +Y of the map points to decreasing v (glTF).
        let dx = strength * fx.cos() * fy.sin();
        let dy = -strength * fx.sin() * fy.cos();
        let n = Vec3::new(-dx, -dy, 1.0).normalize();
        let enc = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
        image::Rgb([enc(n.x), enc(n.y), enc(n.z)])
    })
}

/// The specular-aliasing test: a metallic, low-roughness sphere with a bumpy normal map
/// tiled 8 x 4 times (16 bumps per tile: bumps of about 6 pixels and texels of about a
/// tenth of a pixel at 600x600, so every pixel averages many texels of normals) under
/// one point light, seen from the front.
fn glossy_sphere() -> Vec<u8> {
    let mut b = Builder::default();
    let normals = b.texture("bumps", &bump_normal_map(512, 16.0, 0.8), REPEAT, REPEAT);
    b.materials.push(json!({
        "name": "bumpy_gold",
        "pbrMetallicRoughness": {
            "baseColorFactor": [0.95, 0.78, 0.45, 1.0],
            "metallicFactor": 1.0,
            "roughnessFactor": 0.15
        },
        "normalTexture": { "index": normals, "texCoord": 0 }
    }));
    let mat = b.materials.len() - 1;
    let ball = b.mesh_node("sphere", &sphere(1.0, 96, 192, (8.0, 4.0)), mat);
    let light = b.point_light_node("lamp", Vec3::new(2.5, 3.0, 4.0), 60.0);
    let cam = b.camera_node("camera", perspective(40.0), Vec3::new(0.0, 0.3, 3.6), Vec3::ZERO);
    b.glb(&[ball, light, cam])
}

fn main() -> std::io::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    std::fs::create_dir_all(&dir)?;
    for (name, bytes) in [
        ("checker_plane.glb", checker_plane()),
        ("cube_far.glb", cube_far()),
        ("wrap_modes.glb", wrap_modes()),
        ("default.glb", default_scene()),
        ("glossy_sphere.glb", glossy_sphere()),
    ] {
        std::fs::write(dir.join(name), &bytes)?;
        println!("wrote scenes/{name} ({} bytes)", bytes.len());
    }
    Ok(())
}

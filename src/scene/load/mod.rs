//! glTF 2.0 loading (`.gltf` with external or embedded resources, `.glb`).
//!
//! The `gltf` crate supplies the JSON document model; everything that touches bytes
//! or follows an index is done here with checks, because the crate's importer and
//! validation panic on some malformed inputs and its readers do not decode
//! `KHR_mesh_quantization`. One file per concept:
//!
//! - `container`: GLB chunks or plain JSON, version and required extensions;
//! - `uri` and `buffers`: `data:` URIs, percent-decoded relative files, buffer views;
//! - `accessor`: every component type, normalisation, stride and sparse accessors;
//!   `draco`: KHR_draco_mesh_compression primitives decoded into accessor bytes;
//! - `nodes`, `topology`, `geometry`, `tangents`: triangle meshes, in world space when
//!   drawn once, else once in object space plus instances (`instancing`: meshes
//!   referenced by several nodes, EXT_mesh_gpu_instancing);
//! - `materials`, `images`, `ktx2`, `srgb`: PBR materials and their decoded textures
//!   (KHR_texture_basisu images transcoded by `ktx2`);
//! - `cameras`, `lights`: the rest of the scene.

mod accessor;
mod animation;
mod buffers;
mod cameras;
mod container;
mod draco;
mod error;
mod extensions;
mod features;
mod geometry;
mod images;
mod instancing;
mod ktx2;
mod lights;
mod material_extensions;
mod materials;
mod morph;
mod nodes;
mod skin;
mod srgb;
mod tangents;
mod topology;
mod uri;

pub use animation::AnimationInfo;
pub use error::SceneError;

use super::{Aabb, Instance, Material, Mesh, Placement, Scene};
use accessor::AccessorSource;
use animation::Pose;
use error::Diag;
use geometry::{GeometryStats, PrimitiveJob};
use glam::Mat4;
use std::path::Path;

/// Default [`LoadOptions::max_triangles`]: 30 M world-space triangles, about 10 GB with
/// both accelerators built.
pub const DEFAULT_MAX_TRIANGLES: u64 = 30_000_000;

/// An upper bound of the world-space triangles `placed` nodes instance, from accessor
/// counts alone (index count / 3, or vertex count / 3 without indices, times the
/// node's EXT_mesh_gpu_instancing instance count), saturating.
fn triangle_estimate(root: &gltf::json::Root, placed: &[nodes::Placed]) -> u64 {
    let count = |i: gltf::json::Index<gltf::json::Accessor>| {
        root.accessors.get(i.value()).map_or(0, |a| a.count.0)
    };
    placed
        .iter()
        .filter_map(|p| {
            let mesh = root.nodes.get(p.node)?.mesh.and_then(|m| root.meshes.get(m.value()))?;
            Some((mesh, instancing::instance_count(root, p.node)))
        })
        .flat_map(|(mesh, copies)| mesh.primitives.iter().map(move |prim| (prim, copies)))
        .map(|(prim, copies)| {
            let n = match prim.indices {
                Some(i) => count(i),
                None => prim
                    .attributes
                    .get(&gltf::json::validation::Checked::Valid(gltf::Semantic::Positions))
                    .map_or(0, |&i| count(i)),
            };
            (n / 3).saturating_mul(copies)
        })
        .fold(0u64, u64::saturating_add)
}

/// Options that change how a file is loaded.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// Turn every warning into an error.
    pub strict: bool,
    /// Scene to load, by index or name; `None` is the file's default scene.
    pub scene: Option<String>,
    /// Largest accepted buffer or decoded image, in bytes.
    pub max_bytes: u64,
    /// Largest accepted number of world-space triangles after instancing (a node graph
    /// can multiply a small mesh into billions; refused before anything is built).
    pub max_triangles: u64,
    /// Time in seconds at which the animation is evaluated ([`load`], [`load_from_slice`]).
    pub time: f32,
    /// Animation to apply, by index or name; `None` is the file's first animation.
    pub animation: Option<String>,
    /// Let relative URIs with `..` reach files outside the scene file's folder tree
    /// (refused by default, so a downloaded scene cannot read arbitrary files; absolute
    /// paths and remote schemes are refused either way).
    pub allow_outside_uris: bool,
    /// Keep meshes drawn more than once (several nodes, EXT_mesh_gpu_instancing) once in
    /// object space with one instance per draw (default); `false` expands every draw
    /// into its own world-space copy (memory grows with the instances; the reference the
    /// instanced path is tested against).
    pub instancing: bool,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            strict: false,
            scene: None,
            max_bytes: 1 << 30,
            max_triangles: DEFAULT_MAX_TRIANGLES,
            time: 0.0,
            animation: None,
            allow_outside_uris: false,
            instancing: true,
        }
    }
}

/// Loads the scene in `path`. Relative URIs resolve against its directory.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Scene, SceneError> {
    let mut out = None;
    load_sequence(path, options, &[options.time], |scene| {
        out = Some(scene);
        Ok::<(), SceneError>(())
    })?;
    out.ok_or_else(|| Diag::new(&path.display().to_string(), false).invalid("no scene was built"))
}

/// Loads the scene in `path` posed at each of `times` (seconds of the chosen
/// animation), handing each posed scene to `each` in order. The file is read, its
/// buffers loaded and its images decoded once; only the node transforms, skins,
/// morph targets, cameras and lights are evaluated per time (the textures are shared
/// through their `Arc`s).
pub fn load_sequence<E: From<SceneError>>(
    path: &Path,
    options: &LoadOptions,
    times: &[f32],
    each: impl FnMut(Scene) -> Result<(), E>,
) -> Result<(), E> {
    let name = path.display().to_string();
    let diag = Diag::new(&name, options.strict);
    let bytes = uri::read_file(path, "scene", options.max_bytes, &diag)?;
    let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
    load_sequence_from_slice(&bytes, &name, base, options, times, each)
}

/// Loads a scene from in-memory `.glb` or `.gltf` bytes; relative URIs resolve
/// against `base` (none: only embedded resources are available). `name` is used in
/// messages; when it ends in `.glb` the bytes must be a GLB container.
pub fn load_from_slice(
    bytes: &[u8],
    name: &str,
    base: Option<&Path>,
    options: &LoadOptions,
) -> Result<Scene, SceneError> {
    let mut out = None;
    load_sequence_from_slice(bytes, name, base, options, &[options.time], |scene| {
        out = Some(scene);
        Ok::<(), SceneError>(())
    })?;
    out.ok_or_else(|| Diag::new(name, false).invalid("no scene was built"))
}

/// [`load_sequence`] on in-memory bytes (see [`load_from_slice`]).
pub fn load_sequence_from_slice<E: From<SceneError>>(
    bytes: &[u8],
    name: &str,
    base: Option<&Path>,
    options: &LoadOptions,
    times: &[f32],
    mut each: impl FnMut(Scene) -> Result<(), E>,
) -> Result<(), E> {
    let mut diag = Diag::new(name, options.strict);
    let expect_glb = Path::new(name).extension().is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let parts = container::split(bytes, expect_glb, &diag)?;
    let root = container::parse_json(parts.json, &diag)?;
    let extensions = extensions::classify(&root, &mut diag)?;
    features::warn_ignored(&root, &mut diag)?;
    let base = base.map(|dir| uri::Base { dir, allow_outside: options.allow_outside_uris });
    let buffers = buffers::Buffers::load(&root, parts.bin, base, options.max_bytes, &diag)?;

    // Materials first: they decide which images are decoded and in which colour
    // space, and which meshes need tangents.
    let (mut materials, table) = materials::parse(&root, &mut diag)?;
    let loaded = images::load_textures(
        &root,
        &buffers,
        &table.keys,
        &materials,
        base,
        options.max_bytes,
        &mut diag,
    )?;
    let mut textures = Vec::new();
    let resolved: Vec<Option<usize>> = loaded
        .into_iter()
        .map(|t| {
            t.map(|t| {
                textures.push(t);
                textures.len() - 1
            })
        })
        .collect();
    materials::resolve(&mut materials, &resolved);

    let roots = nodes::scene_roots(&root, options.scene.as_deref(), &diag)?;
    let decoded = if container::uses_extension(&root, draco::EXTENSION) {
        draco::decode_all(&root, &buffers, options.max_bytes, &diag)?
    } else {
        draco::Decoded::new()
    };
    let src = AccessorSource {
        root: &root,
        buffers: &buffers,
        max_bytes: options.max_bytes,
        decoded: &decoded,
    };
    let animations = animation::summaries(&src, &diag)?;
    let chosen = animation::choose(&root, options.animation.as_deref(), &diag)?;
    let document = Document { root: &root, src: &src, roots: &roots, materials: &materials };
    for (k, &time) in times.iter().enumerate() {
        if !time.is_finite() {
            return Err(diag.invalid(format!("animation time {time} is not finite")).into());
        }
        let mut frame_diag = diag.clone();
        let pose = match chosen {
            Some(a) => animation::sample(&src, a, time, document.quantization(), &mut frame_diag)?,
            None => Pose::default(),
        };
        let mut scene = build_posed(&document, &pose, options, &mut frame_diag)?;
        scene.source = name.to_owned();
        if k + 1 == times.len() {
            // The last frame owns the decoded images: a renderer that moves them out
            // of the scene can then free each one once its table is built.
            scene.textures = std::mem::take(&mut textures);
        } else {
            scene.textures.clone_from(&textures);
        }
        scene.extensions.clone_from(&extensions);
        scene.animations.clone_from(&animations);
        scene.animation = chosen;
        scene.time = time;
        scene.warnings = frame_diag.warnings;
        each(scene)?;
    }
    Ok(())
}

/// What does not change between the poses of one file.
struct Document<'a> {
    root: &'a gltf::json::Root,
    src: &'a AccessorSource<'a>,
    roots: &'a [(usize, String)],
    materials: &'a [Material],
}

impl Document<'_> {
    fn quantization(&self) -> bool {
        container::uses_extension(self.root, "KHR_mesh_quantization")
    }
}

/// The morph weights of `nodes[node]`: animated, else the node's, else the mesh's
/// defaults (spec 3.7.2.2), else none.
fn morph_weights<'p>(
    root: &'p gltf::json::Root,
    pose: &'p Pose,
    node: usize,
    mesh: &'p gltf::json::Mesh,
) -> &'p [f32] {
    pose.node(node)
        .and_then(|p| p.weights.as_deref())
        .or(root.nodes[node].weights.as_deref())
        .or(mesh.weights.as_deref())
        .unwrap_or(&[])
}

/// Builds the world-space scene of `document` in `pose` (textures, extensions and
/// the animation list are filled in by the caller).
fn build_posed(
    document: &Document<'_>,
    pose: &Pose,
    options: &LoadOptions,
    diag: &mut Diag,
) -> Result<Scene, SceneError> {
    let (root, src) = (document.root, document.src);
    let mut materials = document.materials.to_vec();
    let placed = nodes::walk(root, document.roots, pose, diag)?;
    let estimate = triangle_estimate(root, &placed);
    if estimate > options.max_triangles {
        return Err(diag.too_many_triangles(estimate, options.max_triangles));
    }
    let quantization = document.quantization();
    // Joint matrices per skin, computed once for all the nodes that use the skin.
    let mut skins: Vec<Option<Vec<Mat4>>> = vec![None; root.skins.len()];
    let worlds = if placed.iter().any(|p| root.nodes[p.node].skin.is_some()) {
        nodes::all_worlds(root, pose, diag)?
    } else {
        Vec::new()
    };
    let mut stats = GeometryStats::default();
    let mut default_material = None;
    let mut meshes = Vec::new();
    let mut instances = Vec::new();
    // Meshes drawn more than once are built once in object space and instanced; the
    // key includes the morph weights, which change the geometry (skinned nodes, posed
    // per node, are always built in world space).
    let shared = instancing::shared_meshes(root, &placed, |node| {
        let mesh = root.nodes[node].mesh.and_then(|m| root.meshes.get(m.value()));
        mesh.map_or_else(Vec::new, |mesh| {
            morph_weights(root, pose, node, mesh).iter().map(|w| w.to_bits()).collect()
        })
    });
    let mut built: std::collections::HashMap<instancing::MeshKey, Vec<usize>> =
        std::collections::HashMap::new();
    for p in &placed {
        let node = &root.nodes[p.node];
        let Some(m) = node.mesh.map(|m| m.value()) else { continue };
        let copies = instancing::transforms(src, p.node, quantization, diag)?;
        let gltf_mesh = root.meshes.get(m).ok_or_else(|| {
            diag.json(
                format!("nodes[{}].mesh", p.node),
                format!("mesh {m} does not exist ({} meshes)", root.meshes.len()),
            )
        })?;
        let joints = match node.skin.map(|s| s.value()) {
            Some(sk) => {
                if sk >= skins.len() {
                    return Err(diag.json(
                        format!("nodes[{}].skin", p.node),
                        format!("skin {sk} does not exist ({} skins)", skins.len()),
                    ));
                }
                if skins[sk].is_none() {
                    skins[sk] = Some(skin::joint_matrices(src, sk, &worlds, diag)?);
                }
                skins[sk].as_deref()
            }
            None => None,
        };
        let weights = morph_weights(root, pose, p.node, gltf_mesh);
        let key =
            instancing::MeshKey { mesh: m, weights: weights.iter().map(|w| w.to_bits()).collect() };
        let instanced = options.instancing
            && node.skin.is_none()
            && (copies.is_some() || shared.contains(&key));
        // Node-to-world transforms of this node's draws.
        let worlds: Vec<Mat4> = match &copies {
            None => vec![p.world],
            Some(instances) => instances.iter().map(|t| p.world * *t).collect(),
        };
        if instanced {
            if let Some(locals) = built.get(&key) {
                instances.reserve(worlds.len() * locals.len());
                for &w in &worlds {
                    instances.extend(locals.iter().map(|&l| Instance::new(l, w)));
                }
                continue;
            }
        }
        let mut locals = Vec::new();
        for (k, prim) in gltf_mesh.primitives.iter().enumerate() {
            let material = match prim.material.map(|i| i.value()) {
                // Compared with the file's count: a default material may follow them.
                Some(i) if i < root.materials.len() => i,
                Some(i) => {
                    return Err(diag.json(
                        format!("meshes[{m}].primitives[{k}].material"),
                        format!("material {i} does not exist ({} materials)", root.materials.len()),
                    ))
                }
                None => *default_material.get_or_insert_with(|| {
                    materials.push(Material::default());
                    materials.len() - 1
                }),
            };
            let name = format!(
                "{}/{}[{k}]",
                node.name.as_deref().unwrap_or(&format!("nodes[{}]", p.node)),
                gltf_mesh.name.as_deref().unwrap_or(&format!("meshes[{m}]")),
            );
            // Tangents for the base normal map, else for the clearcoat's.
            let mat = &materials[material];
            let coat_map = mat.clearcoat.as_ref().and_then(|c| c.normal_texture.as_ref());
            let normal_map_set = mat.normal_texture.as_ref().or(coat_map).map(|t| t.tex_coord);
            // An instanced mesh is built once with the identity (object space), a mesh
            // drawn once straight in world space (the flat case).
            let draws: Vec<Mat4> = if instanced { vec![Mat4::IDENTITY] } else { worlds.clone() };
            for (i, world) in draws.into_iter().enumerate() {
                let job = PrimitiveJob {
                    mesh: m,
                    primitive: k,
                    world,
                    name: if worlds.len() > 1 && !instanced {
                        format!("{name}#{i}")
                    } else {
                        name.clone()
                    },
                    material,
                    normal_map_set,
                    morph_weights: weights,
                    joints,
                };
                if let Some(mesh) = geometry::build(src, &job, quantization, &mut stats, diag)? {
                    meshes.push(mesh);
                    if instanced {
                        locals.push(meshes.len() - 1);
                    } else {
                        instances.push(Instance::new(meshes.len() - 1, Mat4::IDENTITY));
                    }
                }
            }
        }
        if instanced {
            instances.reserve(worlds.len() * locals.len());
            for &w in &worlds {
                instances.extend(locals.iter().map(|&l| Instance::new(l, w)));
            }
            built.insert(key, locals);
        }
    }
    report(&stats, diag)?;
    // The renderer keeps the scene for the whole render: no growth slack (with many
    // instancing nodes, `instances` grew by doubling).
    instances.shrink_to_fit();
    meshes.shrink_to_fit();

    let bounds = instance_bounds(&meshes, &instances);
    let cameras = cameras::cameras(root, &placed, diag)?;
    let lights = lights::lights(root, &placed, diag)?;
    Ok(Scene { meshes, instances, materials, cameras, lights, bounds, ..Scene::default() })
}

/// Above this many instanced vertices, an instance's bounds are its mesh box's
/// transformed corners instead of its transformed vertices (looser but O(1)).
const EXACT_BOUNDS_VERTICES: usize = 1 << 24;

/// World-space bounds of all instances: exact (every vertex placed) unless the scene
/// places more than [`EXACT_BOUNDS_VERTICES`] vertices.
fn instance_bounds(meshes: &[Mesh], instances: &[Instance]) -> Aabb {
    let placed: usize = instances.iter().map(|i| meshes[i.mesh].positions.len()).sum();
    let local: Vec<Aabb> = meshes
        .iter()
        .map(|m| {
            let mut b = Aabb::EMPTY;
            m.positions.iter().for_each(|p| b.grow(*p));
            b
        })
        .collect();
    let mut bounds = Aabb::EMPTY;
    for inst in instances {
        let (mesh, pl): (&Mesh, &Placement) = (&meshes[inst.mesh], &inst.placement);
        let b = local[inst.mesh];
        if pl.identity || b.is_empty() {
            if !b.is_empty() {
                bounds.grow(b.min);
                bounds.grow(b.max);
            }
        } else if placed <= EXACT_BOUNDS_VERTICES {
            mesh.positions.iter().for_each(|p| bounds.grow(pl.point(*p)));
        } else {
            let (lo, hi) = crate::accel::instance::world_box(&pl.transform, b.min, b.max);
            bounds.grow(lo);
            bounds.grow(hi);
        }
    }
    bounds
}

/// One warning per kind of thing dropped while building geometry.
fn report(stats: &GeometryStats, diag: &mut Diag) -> Result<(), SceneError> {
    if stats.non_finite > 0 {
        diag.warn(format!(
            "dropped {} triangles with NaN or infinite vertex positions",
            stats.non_finite
        ))?;
    }
    if stats.degenerate > 0 {
        diag.warn(format!("dropped {} degenerate (zero-area) triangles", stats.degenerate))?;
    }
    if stats.skipped_primitives > 0 {
        diag.warn(format!(
            "skipped {} point or line primitives (only triangles are rendered)",
            stats.skipped_primitives
        ))?;
    }
    if stats.leftover_indices > 0 {
        diag.warn(format!(
            "ignored {} trailing indices of triangle lists whose length is not a multiple of 3",
            stats.leftover_indices
        ))?;
    }
    if stats.tangent_failures > 0 {
        diag.warn(format!(
            "{} meshes have a normal map but no tangents could be generated (missing texture coordinates)",
            stats.tangent_failures
        ))?;
    }
    Ok(())
}

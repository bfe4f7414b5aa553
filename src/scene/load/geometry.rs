//! Mesh primitives (spec 3.7.2) turned into world-space [`Mesh`]es: attributes
//! decoded, topology converted, triangles with NaN/Inf or zero-area positions dropped
//! (and counted), winding flipped under mirroring transforms, normals generated when
//! absent and tangents when a normal map needs them.

use super::accessor::{AccessorSource, Floats, Semantic};
use super::error::{Diag, SceneError};
use super::morph::{self, Morphable};
use super::skin;
use super::tangents;
use super::topology;
use crate::scene::Mesh;
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use gltf::json::mesh::Semantic as GltfSemantic;
use gltf::json::validation::Checked;

/// Counts of things dropped or skipped across all primitives, reported once each.
#[derive(Default, Debug)]
pub(crate) struct GeometryStats {
    /// Triangles dropped because a vertex position was NaN or infinite.
    pub non_finite: usize,
    /// Triangles dropped because they had zero area.
    pub degenerate: usize,
    /// Point and line primitives skipped.
    pub skipped_primitives: usize,
    /// Trailing indices of triangle lists that did not make a whole triangle.
    pub leftover_indices: usize,
    /// Meshes whose normal map needed tangents that could not be generated.
    pub tangent_failures: usize,
}

/// One primitive instance to build.
pub(crate) struct PrimitiveJob<'a> {
    /// `meshes[mesh]`.
    pub mesh: usize,
    /// `.primitives[primitive]`.
    pub primitive: usize,
    /// Node world transform.
    pub world: Mat4,
    /// Name for messages.
    pub name: String,
    /// Index into the scene's materials.
    pub material: usize,
    /// TEXCOORD set of the material's normal map, when it has one (tangents needed).
    pub normal_map_set: Option<usize>,
    /// Morph target weights (empty: none).
    pub morph_weights: &'a [f32],
    /// World-space joint matrices of the node's skin; when present they replace
    /// `world` (spec 3.7.3).
    pub joints: Option<&'a [Mat4]>,
}

fn vec3s(f: &Floats) -> Vec<Vec3> {
    f.values.chunks_exact(3).map(Vec3::from_slice).collect()
}

/// Builds the mesh of `job`, or `None` for a point or line primitive or one left
/// without triangles.
pub(crate) fn build(
    src: &AccessorSource<'_>,
    job: &PrimitiveJob<'_>,
    quantization_declared: bool,
    stats: &mut GeometryStats,
    diag: &Diag,
) -> Result<Option<Mesh>, SceneError> {
    let root = src.root;
    let path = format!("meshes[{}].primitives[{}]", job.mesh, job.primitive);
    let prim = &root.meshes[job.mesh].primitives[job.primitive];
    let Checked::Valid(mode) = prim.mode else {
        return Err(diag.json(format!("{path}.mode"), "not a valid primitive mode"));
    };
    let attribute =
        |s: &GltfSemantic| prim.attributes.get(&Checked::Valid(s.clone())).map(|i| i.value());
    let pos_index = attribute(&GltfSemantic::Positions).ok_or_else(|| {
        diag.json(format!("{path}.attributes"), "primitive has no POSITION attribute")
    })?;
    let Some(_) = topology::triangles(mode, &[]) else {
        stats.skipped_primitives += 1;
        return Ok(None);
    };

    let read = |semantic: Semantic, index: usize, name: &str| -> Result<Floats, SceneError> {
        let from = format!("{path}.attributes.{name}");
        let (f, quantized) = src.floats(index, semantic, &from, diag)?;
        if quantized && !quantization_declared {
            return Err(diag.json(
                from,
                format!(
                    "accessor {index} stores {name} as integers, which needs KHR_mesh_quantization, \
                     but the file does not list it in extensionsUsed"
                ),
            ));
        }
        Ok(f)
    };
    let mut positions_local = vec3s(&read(Semantic::Position, pos_index, "POSITION")?);
    let n = positions_local.len();
    let same_count = |f: Floats, name: &str| -> Result<Floats, SceneError> {
        if f.count() != n {
            return Err(diag.json(
                format!("{path}.attributes.{name}"),
                format!("has {} elements but POSITION has {n}", f.count()),
            ));
        }
        Ok(f)
    };
    let mut normals_local = match attribute(&GltfSemantic::Normals) {
        Some(i) => Some(vec3s(&same_count(read(Semantic::Normal, i, "NORMAL")?, "NORMAL")?)),
        None => None,
    };
    let mut tangents_local = match attribute(&GltfSemantic::Tangents) {
        Some(i) => {
            let f = same_count(read(Semantic::Tangent, i, "TANGENT")?, "TANGENT")?;
            Some(f.values.chunks_exact(4).map(Vec4::from_slice).collect::<Vec<_>>())
        }
        None => None,
    };
    if job.morph_weights.iter().any(|&w| w != 0.0) {
        let attrs = Morphable {
            positions: &mut positions_local,
            normals: normals_local.as_deref_mut(),
            tangents: tangents_local.as_deref_mut(),
        };
        morph::apply(src, prim, &path, job.morph_weights, quantization_declared, attrs, diag)?;
    }
    let skinning = match job.joints {
        Some(joints) => Some(skin::vertex_matrices(src, prim, &path, joints, n, diag)?),
        None => None,
    };
    let mut texcoords: [Option<Vec<Vec2>>; 2] = [None, None];
    for (set, slot) in texcoords.iter_mut().enumerate() {
        if let Some(i) = attribute(&GltfSemantic::TexCoords(set as u32)) {
            let name = format!("TEXCOORD_{set}");
            let f = same_count(read(Semantic::TexCoord, i, &name)?, &name)?;
            *slot = Some(f.values.chunks_exact(2).map(Vec2::from_slice).collect());
        }
    }
    let colors = match attribute(&GltfSemantic::Colors(0)) {
        Some(i) => {
            let f = same_count(read(Semantic::Color, i, "COLOR_0")?, "COLOR_0")?;
            Some(if f.components == 3 {
                f.values.chunks_exact(3).map(|c| Vec3::from_slice(c).extend(1.0)).collect()
            } else {
                f.values.chunks_exact(4).map(Vec4::from_slice).collect::<Vec<_>>()
            })
        }
        None => None,
    };

    let indices: Vec<u32> = match prim.indices {
        Some(i) => {
            let from = format!("{path}.indices");
            let idx = src.indices(i.value(), &from, diag)?;
            if let Some((k, &v)) = idx.iter().enumerate().find(|(_, &v)| v as usize >= n) {
                return Err(diag.json(
                    from,
                    format!(
                        "index {v} (element {k} of accessor {}) is past the vertex count {n}",
                        i.value()
                    ),
                ));
            }
            idx
        }
        None => (0..n as u32).collect(),
    };
    let Some((tris, leftover)) = topology::triangles(mode, &indices) else {
        return Ok(None);
    };
    stats.leftover_indices += leftover;

    // World space. Normals use the inverse transpose (spec 3.7.2.1 / standard normal
    // transform); a mirroring transform (det < 0) reverses winding, so triangles are
    // flipped back to counter-clockwise and tangent handedness is negated. A skinned
    // vertex has its own matrix (the weighted joint matrices).
    let placement = match &skinning {
        Some(per_vertex) => Placement::PerVertex(per_vertex),
        None => Placement::Rigid(job.world),
    };
    let positions: Vec<Vec3> = positions_local
        .iter()
        .enumerate()
        .map(|(i, &p)| placement.matrix(i).transform_point3(p))
        .collect();

    let mut kept = Vec::with_capacity(tris.len());
    for t in tris {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            stats.non_finite += 1;
            continue;
        }
        if (b - a).cross(c - a).length_squared() == 0.0
            || t[0] == t[1]
            || t[1] == t[2]
            || t[0] == t[2]
        {
            stats.degenerate += 1;
            continue;
        }
        let mirrored = placement.linear(t[0] as usize).determinant() < 0.0;
        kept.push(if mirrored { [t[0], t[2], t[1]] } else { t });
    }

    let mut mesh = Mesh {
        name: job.name.clone(),
        positions,
        normals: Vec::new(),
        tangents: tangents_local.map(|ts| {
            ts.iter()
                .enumerate()
                .map(|(i, t)| {
                    let linear = placement.linear(i);
                    let sign = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
                    let v = (linear * t.truncate()).normalize_or_zero();
                    v.extend(if t.w < 0.0 { -sign } else { sign })
                })
                .collect()
        }),
        texcoords,
        colors,
        indices: kept,
        material: job.material,
    };
    mesh.normals = match normals_local {
        Some(ns) => {
            let rigid = match placement {
                Placement::Rigid(m) => Some(normal_matrix(Mat3::from_mat4(m))),
                Placement::PerVertex(_) => None,
            };
            ns.iter()
                .enumerate()
                .map(|(i, &v)| {
                    let m = rigid.unwrap_or_else(|| normal_matrix(placement.linear(i)));
                    (m * v).normalize_or_zero()
                })
                .collect()
        }
        None => vec![Vec3::ZERO; n],
    };
    fill_missing_normals(&mut mesh);
    compact(&mut mesh);
    if mesh.indices.is_empty() {
        return Ok(None);
    }
    if let (Some(set), None) = (job.normal_map_set, &mesh.tangents) {
        if !tangents::generate(&mut mesh, set) {
            stats.tangent_failures += 1;
        }
    }
    Ok(Some(mesh))
}

/// How a primitive's vertices go to world space.
enum Placement<'a> {
    /// One node transform for every vertex.
    Rigid(Mat4),
    /// A skinning matrix per vertex.
    PerVertex(&'a [Mat4]),
}

impl Placement<'_> {
    fn matrix(&self, vertex: usize) -> Mat4 {
        match self {
            Placement::Rigid(m) => *m,
            Placement::PerVertex(ms) => ms.get(vertex).copied().unwrap_or(Mat4::IDENTITY),
        }
    }

    fn linear(&self, vertex: usize) -> Mat3 {
        Mat3::from_mat4(self.matrix(vertex))
    }
}

/// The inverse transpose of `linear`, or `linear` itself when it is singular.
fn normal_matrix(linear: Mat3) -> Mat3 {
    let det = linear.determinant();
    if det != 0.0 && det.is_finite() {
        linear.inverse().transpose()
    } else {
        linear
    }
}

/// Replaces zero or non-finite normals with area-weighted face normals (the
/// unnormalised cross product weights each face by twice its area).
fn fill_missing_normals(mesh: &mut Mesh) {
    let needs: Vec<bool> =
        mesh.normals.iter().map(|n| !n.is_finite() || *n == Vec3::ZERO).collect();
    if !needs.iter().any(|&b| b) {
        return;
    }
    let mut acc = vec![Vec3::ZERO; mesh.positions.len()];
    for t in &mesh.indices {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            acc[i as usize] += face;
        }
    }
    for (i, n) in mesh.normals.iter_mut().enumerate() {
        if needs[i] {
            *n = acc[i].try_normalize().unwrap_or(Vec3::Z);
        }
    }
}

/// Drops vertices no kept triangle uses: those of dropped triangles may be NaN (the
/// accelerators refuse any non-finite vertex, used or not), and unused ones would
/// widen the scene bounds.
fn compact(mesh: &mut Mesh) {
    let mut used = vec![false; mesh.positions.len()];
    for &v in mesh.indices.iter().flatten() {
        used[v as usize] = true;
    }
    if used.iter().all(|&u| u) {
        return;
    }
    let mut remap = vec![u32::MAX; mesh.positions.len()];
    let mut order = Vec::new();
    for t in mesh.indices.iter_mut() {
        for v in t.iter_mut() {
            let slot = &mut remap[*v as usize];
            if *slot == u32::MAX {
                *slot = order.len() as u32;
                order.push(*v as usize);
            }
            *v = *slot;
        }
    }
    mesh.positions = order.iter().map(|&i| mesh.positions[i]).collect();
    mesh.normals = order.iter().map(|&i| mesh.normals[i]).collect();
    if let Some(t) = &mut mesh.tangents {
        *t = order.iter().map(|&i| t[i]).collect();
    }
    for t in mesh.texcoords.iter_mut().flatten() {
        *t = order.iter().map(|&i| t[i]).collect();
    }
    if let Some(c) = &mut mesh.colors {
        *c = order.iter().map(|&i| c[i]).collect();
    }
}

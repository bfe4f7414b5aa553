//! Tangent generation with MikkTSpace (Mikkelsen 2008, "Simulation of wrinkled
//! surfaces revisited"), the algorithm glTF 2.0 names for meshes without TANGENT
//! (spec 3.7.2.1). Uses the `mikktspace` crate; its interface speaks plain arrays, so
//! no glam version has to match.

use crate::scene::Mesh;
use glam::{Vec2, Vec3, Vec4};
use std::collections::HashMap;

/// Un-indexed view of a mesh that mikktspace reads and writes per face corner.
struct Corners<'a> {
    mesh: &'a Mesh,
    uvs: &'a [Vec2],
    tangents: Vec<[f32; 4]>,
}

impl mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len()
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.mesh.indices[face][vert] as usize].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.mesh.indices[face][vert] as usize].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        // glTF's v axis points down the image; MikkTSpace expects v up (OpenGL), so the
        // bitangent sign it returns matches glTF's "+Y up" normal maps after the flip.
        let uv = self.uvs[self.mesh.indices[face][vert] as usize];
        [uv.x, 1.0 - uv.y]
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        if let Some(t) = self.tangents.get_mut(face * 3 + vert) {
            *t = tangent;
        }
    }
}

/// Generates tangents for `mesh` from TEXCOORD set `set`. Vertices whose corners get
/// different tangents are split so each keeps one. Returns false (mesh unchanged) when
/// the set is missing or MikkTSpace fails.
pub(crate) fn generate(mesh: &mut Mesh, set: usize) -> bool {
    let Some(uvs) = mesh.texcoords.get(set).and_then(|t| t.as_ref()) else {
        return false;
    };
    // MikkTSpace has no defined behaviour for NaN input; such meshes keep no tangents.
    let finite = mesh.indices.iter().flatten().all(|&v| {
        let v = v as usize;
        mesh.positions[v].is_finite() && mesh.normals[v].is_finite() && uvs[v].is_finite()
    });
    if !finite {
        return false;
    }
    let mut corners =
        Corners { mesh, uvs, tangents: vec![[1.0, 0.0, 0.0, 1.0]; mesh.indices.len() * 3] };
    if !mikktspace::generate_tangents(&mut corners) {
        return false;
    }
    let generated = corners.tangents;
    // Weld: one output vertex per (input vertex, tangent) pair.
    let mut map: HashMap<(u32, [u32; 4]), u32> = HashMap::with_capacity(mesh.positions.len());
    let mut remap: Vec<u32> = Vec::with_capacity(mesh.positions.len());
    let mut tangents: Vec<Vec4> = Vec::with_capacity(mesh.positions.len());
    let mut indices = mesh.indices.clone();
    for (f, tri) in indices.iter_mut().enumerate() {
        for (k, v) in tri.iter_mut().enumerate() {
            let t = generated[f * 3 + k];
            let key = (*v, t.map(f32::to_bits));
            let next = remap.len() as u32;
            let id = *map.entry(key).or_insert_with(|| {
                remap.push(*v);
                let t = Vec4::from_array(t);
                tangents.push(if t.is_finite() { t } else { Vec4::new(1.0, 0.0, 0.0, 1.0) });
                next
            });
            *v = id;
        }
    }
    if remap.len() != mesh.positions.len()
        || remap.iter().enumerate().any(|(i, &v)| v as usize != i)
    {
        let pick3 = |src: &[Vec3]| remap.iter().map(|&v| src[v as usize]).collect::<Vec<_>>();
        mesh.positions = pick3(&mesh.positions);
        mesh.normals = pick3(&mesh.normals);
        for t in mesh.texcoords.iter_mut().flatten() {
            *t = remap.iter().map(|&v| t[v as usize]).collect();
        }
        if let Some(c) = &mut mesh.colors {
            *c = remap.iter().map(|&v| c[v as usize]).collect();
        }
    }
    mesh.indices = indices;
    mesh.tangents = Some(tangents);
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_follows_u_on_a_flat_quad() {
        // A quad in the XY plane, facing +Z, with u along +X and v (glTF, down) along -Y.
        let mut mesh = Mesh {
            positions: vec![
                Vec3::new(0., 0., 0.),
                Vec3::new(1., 0., 0.),
                Vec3::new(1., 1., 0.),
                Vec3::new(0., 1., 0.),
            ],
            normals: vec![Vec3::Z; 4],
            texcoords: [
                Some(vec![
                    Vec2::new(0., 1.),
                    Vec2::new(1., 1.),
                    Vec2::new(1., 0.),
                    Vec2::new(0., 0.),
                ]),
                None,
            ],
            indices: vec![[0, 1, 2], [0, 2, 3]],
            ..Default::default()
        };
        assert!(generate(&mut mesh, 0));
        let t = mesh.tangents.clone().unwrap_or_default();
        assert_eq!(t.len(), 4, "no vertex needed splitting");
        for t in t {
            assert!((t.truncate() - Vec3::X).length() < 1e-5, "{t}");
            // bitangent = cross(N, T) * w must point to image "up" = -v = +Y here.
            assert!((Vec3::Z.cross(t.truncate()) * t.w - Vec3::Y).length() < 1e-5, "{t}");
        }
    }
}

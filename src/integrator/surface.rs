//! A hit turned into what the integrator needs: position, frame, BRDF, emission,
//! with textures filtered over the ray cone's footprint.

use super::cone::{triangle_curvature, uv_footprint, RayCone};
use crate::footprint::UvFootprint;
use crate::ray::Hit;
use crate::render::surface::{interpolate, SurfacePoint};
use crate::scene::{Material, Mesh, Scene};
use crate::shading::{evaluate, normal_map, MetalRoughBrdf, SurfaceParams};
use crate::texture::PreparedTexture;
use glam::Vec3;

/// A point being shaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingPoint {
    /// World position.
    pub position: Vec3,
    /// Unit geometric normal on the side the light arrives from (towards the viewer).
    pub ng: Vec3,
    /// Unit shading normal (normal-mapped), same side as `ng`.
    pub n: Vec3,
    /// The BRDF at the point.
    pub brdf: MetalRoughBrdf,
    /// Surface curvature estimate (for the cone leaving it).
    pub curvature: f32,
}

/// The shading frame of a hit: `(ng, n)` facing the viewer along `v`, the shading
/// normal normal-mapped when the material has a map, and bent back to just above the
/// horizon where interpolation or the map made it face away (silhouettes).
pub fn shading_frame(
    sp: &SurfacePoint,
    material: &Material,
    params: &SurfaceParams,
    v: Vec3,
    front: bool,
) -> (Vec3, Vec3) {
    let mut n = sp.n;
    if let (Some(ts), Some(t)) = (
        params.normal_ts,
        material.normal_texture.as_ref().and_then(|t| sp.tangent_for(t.tex_coord)),
    ) {
        n = normal_map::perturb(n, t, ts);
    }
    let (ng, mut n) = if front { (sp.ng, n) } else { (-sp.ng, -n) };
    let nv = n.dot(v);
    if nv < 1e-3 {
        n = (n + v * (1e-3 - nv)).normalize_or(ng);
    }
    (ng, n)
}

/// Curvature of the hit triangle from its vertex normals (0 without normals).
pub fn hit_curvature(mesh: &Mesh, prim: u32) -> f32 {
    let Some(t) = mesh.indices.get(prim as usize) else { return 0.0 };
    let idx = [t[0] as usize, t[1] as usize, t[2] as usize];
    let get = |v: &[Vec3]| -> Option<[Vec3; 3]> {
        Some([*v.get(idx[0])?, *v.get(idx[1])?, *v.get(idx[2])?])
    };
    match (get(&mesh.positions), get(&mesh.normals)) {
        (Some(p), Some(n)) => triangle_curvature(p, n),
        _ => 0.0,
    }
}

/// A secondary hit evaluated with the cone's footprint.
#[derive(Clone, Copy, Debug)]
pub struct EvaluatedHit<'s> {
    /// Interpolated attributes.
    pub sp: SurfacePoint,
    /// Mesh.
    pub mesh: &'s Mesh,
    /// Material.
    pub material: &'s Material,
    /// Material inputs after the texture lookups.
    pub params: SurfaceParams,
    /// Whether the ray hit the front face.
    pub front: bool,
}

/// Looks up `mesh`'s material (the default for a missing index).
pub fn material_of<'s>(
    scene: &'s Scene,
    default: &'s Material,
    geom: u32,
) -> Option<(&'s Mesh, &'s Material)> {
    let mesh = scene.meshes.get(geom as usize)?;
    Some((mesh, scene.materials.get(mesh.material).unwrap_or(default)))
}

/// Evaluates the material at `hit` of a ray with unit direction `dir` whose cone has
/// width `cone.width` at the hit.
pub fn evaluate_hit<'s>(
    scene: &'s Scene,
    default: &'s Material,
    textures: &[PreparedTexture],
    hit: &Hit,
    dir: Vec3,
    cone: RayCone,
) -> Option<EvaluatedHit<'s>> {
    let (mesh, material) = material_of(scene, default, hit.geom_id)?;
    let sp = interpolate(mesh, hit)?;
    let front = sp.ng.dot(dir) < 0.0;
    let fps: [Option<UvFootprint>; 2] = std::array::from_fn(|set| {
        let uv = sp.uv[set]?;
        let (dpdu, dpdv) = sp.dpduv[set]?;
        Some(uv_footprint(cone.width, dir, uv, sp.ng, dpdu, dpdv))
    });
    let params = evaluate(material, sp.color, |t| {
        let fp = fps.get(t.tex_coord).copied().flatten()?;
        Some(textures.get(t.texture)?.sample(&fp.transformed(&t.transform)))
    });
    Some(EvaluatedHit { sp, mesh, material, params, front })
}

impl EvaluatedHit<'_> {
    /// The shading point seen along unit `dir`; `lambertian` replaces the glTF BRDF
    /// by a Lambertian one of the base colour (the white-furnace reference).
    pub fn shading_point(&self, dir: Vec3, lambertian: bool) -> ShadingPoint {
        let v = -dir;
        let (ng, n) = shading_frame(&self.sp, self.material, &self.params, v, self.front);
        let p = &self.params;
        let base = p.base_color.truncate();
        ShadingPoint {
            position: self.sp.position,
            ng,
            n,
            brdf: if lambertian {
                MetalRoughBrdf::lambertian(base)
            } else {
                MetalRoughBrdf::new(base, p.metallic, p.roughness)
            },
            curvature: hit_curvature(self.mesh, self.sp.prim_id),
        }
    }

    /// Emitted radiance towards the viewer (front faces, and back faces of
    /// double-sided materials).
    pub fn emission(&self) -> Vec3 {
        if self.front || self.material.double_sided {
            self.params.emissive
        } else {
            Vec3::ZERO
        }
    }

    /// Base-colour alpha.
    pub fn alpha(&self) -> f32 {
        self.params.base_color.w
    }
}

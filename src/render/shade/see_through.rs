//! What the deterministic `direct` integrator sees through a transmissive surface
//! (`KHR_materials_transmission`, with `KHR_materials_volume` refraction).
//!
//! Whitted-style (Whitted 1980, "An Improved Illumination Model for Shaded Display"):
//! the surface adds `tint (1 - F(n.v)) L(t)`, the radiance `L` along its smooth
//! transmitted ray `t` ([`MetalRoughBrdf::smooth_transmission`]: straight on through
//! a thin wall, refracted by Snell's law into and out of a volume), attenuated by
//! Beer-Lambert `exp(-sigma_t d)` over the distance `d` travelled inside. The next
//! surface is shaded like a primary hit — punctual lights, ambient, and its own
//! transmission — up to [`MAX_DEPTH`] transmissions; a ray that leaves the scene sees
//! the background. What this leaves out, by design (it stays noise-free): roughness
//! does not blur what is seen (use `--integrator path`), rays reflected inside a volume
//! (total internal reflection) end dark, and transmissive surfaces cast full shadows
//! from punctual lights. Textures behind are filtered over the ray cone's footprint,
//! as the path tracer's secondary hits are.

use super::{continue_ray, offset_scale, Background, ShadeContext, ShadeCounters, Shaded};
use crate::integrator::surface::{evaluate_hit, Interior};
use crate::integrator::RayCone;
use crate::ray::Ray;
use crate::sampling::PixelSampler;
use crate::shading::MetalRoughBrdf;
use glam::Vec3;

/// Most transmissions followed from one camera ray (a glass sphere in front of a
/// glass sphere).
pub const MAX_DEPTH: u32 = 4;

/// Where a transmitted ray leaves: the shading frame of the transmissive point.
pub struct Frame {
    /// World position.
    pub position: Vec3,
    /// Unit geometric normal on the viewer's side.
    pub ng: Vec3,
    /// Unit shading normal on the viewer's side.
    pub n: Vec3,
    /// Unit direction towards the viewer.
    pub v: Vec3,
    /// The volume behind the surface, if it bounds one.
    pub interior: Option<Interior>,
}

impl ShadeContext<'_> {
    /// Radiance transmitted towards `from.v` by a surface of BSDF `brdf`, whose cone
    /// at the point is `cone`, after `depth` earlier transmissions.
    pub(super) fn see_through(
        &self,
        brdf: &MetalRoughBrdf,
        from: &Frame,
        cone: RayCone,
        depth: u32,
        sampler: &mut PixelSampler,
        counters: &mut ShadeCounters,
    ) -> Vec3 {
        if depth >= MAX_DEPTH {
            return Vec3::ZERO;
        }
        let Some((dir, weight)) = brdf.smooth_transmission(from.n, from.v) else {
            return Vec3::ZERO;
        };
        if from.ng.dot(dir) >= 0.0 {
            // The shading normal bends the ray back out of the geometric surface.
            return Vec3::ZERO;
        }
        let inside = from.interior.filter(|i| i.contains(dir));
        let org = from.position - from.ng * offset_scale(from.position);
        let mut ray = Ray::new(org, dir);
        for _ in 0..super::MAX_LAYERS {
            counters.extra_rays += 1;
            let Some(hit) = self.accel.intersect(&ray) else {
                let bg = match (self.background, self.env) {
                    (Background::Env, Some(env)) => env.radiance(dir),
                    _ => self.background.seen(self.lighting).0,
                };
                let att = inside.map_or(Vec3::ONE, |i| i.transmittance(f32::INFINITY));
                return weight * att * bg;
            };
            let at = cone.travel(hit.t);
            let scene = self.scene;
            let Some(eh) = evaluate_hit(scene, self.default_material, self.textures, &hit, dir, at)
            else {
                ray = continue_ray(&ray, hit.t);
                continue;
            };
            // Blends are seen when at least half opaque (deterministic).
            if eh.passes(|| 0.5) {
                ray = continue_ray(&ray, hit.t);
                continue;
            }
            let shaded = Shaded {
                mesh: &eh.mesh,
                material: eh.material,
                sp: &eh.sp,
                params: &eh.params,
                front: eh.front,
                wide: None,
            };
            // No tracer here (it would have taken the layer's light): always final.
            let (color, _) = self.radiance(&shaded, &ray, at, depth + 1, sampler, counters);
            let color = color.color;
            let att = inside.map_or(Vec3::ONE, |i| i.transmittance(hit.t));
            return weight * att * color;
        }
        Vec3::ZERO
    }
}

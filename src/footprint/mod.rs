//! A pixel's footprint in UV space, from its 5-ray bundle (ray differentials,
//! Igehy 1999), with reduced footprints when corner rays miss.
//!
//! Layout: [`jacobian`] (a triangle's dp/du, dp/dv and their least-squares inverse),
//! [`validity`] (which corner hits may be used), [`tangent_plane`] (missing corners from
//! the centre hit's tangent plane or the camera spread), `bundle` (the case logic
//! behind [`from_bundle`]) and [`UvTransform`] (`KHR_texture_transform`, applied to
//! footprints per texture). Nothing here imports the scene: the arrows run downwards.

mod bundle;
pub mod jacobian;
pub mod tangent_plane;
mod uv_transform;
pub mod validity;

pub use jacobian::{triangle_dpdu_dpdv, UvMap};
pub use uv_transform::UvTransform;

use crate::ray::Ray;
use glam::{Vec2, Vec3};

/// How a footprint was obtained; written to the `bundle.case` AOV.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum BundleCase {
    /// All four corner rays hit the centre's surface consistently.
    FourCorners = 0,
    /// Three good corners; the fourth completes a parallelogram.
    ThreeCorners = 1,
    /// Two good corners, mirrored through the centre.
    TwoCorners = 2,
    /// Missing corners intersected with the centre hit's tangent plane.
    TangentPlane = 3,
    /// Tangent plane parallel to the rays: pbrt-v4's camera-minimum approximation.
    CameraApprox = 4,
}

/// What the renderer knows about one ray's hit, for footprint purposes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceSample {
    /// Object id: the instance that was hit (the mesh in a flat scene), so that corners
    /// on another placement of the same mesh count as another surface.
    pub geom_id: u32,
    /// Triangle id.
    pub prim_id: u32,
    /// World-space hit position.
    pub position: Vec3,
    /// Interpolated UV of the texture coordinate set in question.
    pub uv: Vec2,
}

/// The centre ray's hit with the local surface frame the footprint needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CenterSurface {
    /// The hit itself.
    pub sample: SurfaceSample,
    /// Unit geometric normal of the hit triangle.
    pub normal: Vec3,
    /// dP/du of the hit triangle for this UV set (may be degenerate).
    pub dpdu: Vec3,
    /// dP/dv of the hit triangle for this UV set (may be degenerate).
    pub dpdv: Vec3,
}

/// How wide a pixel is when nothing better is known (pbrt-v4's camera minimum
/// differentials, reduced to a spread): world size at the camera plus angle per pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSpread {
    /// World-space pixel width at the ray origin (orthographic cameras).
    pub pixel_size: f32,
    /// Angle subtended by one pixel, radians (perspective cameras).
    pub pixel_angle: f32,
}

/// A pixel footprint in UV space: the centre ray's UV and the UVs of the four
/// pixel corners (raster order (x,y), (x+1,y), (x+1,y+1), (x,y+1)), measured or
/// reconstructed, and which case produced them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvFootprint {
    /// UV of the centre ray's hit.
    pub center: Vec2,
    /// UV of the pixel's corners.
    pub corners: [Vec2; 4],
    /// Which case produced the corners.
    pub case: BundleCase,
}

impl UvFootprint {
    /// A footprint of one point (no area).
    pub fn point(uv: Vec2) -> Self {
        Self { center: uv, corners: [uv; 4], case: BundleCase::FourCorners }
    }

    /// The footprint under a `KHR_texture_transform` (affine, so corners map exactly).
    pub fn transformed(&self, t: &UvTransform) -> Self {
        Self {
            center: t.apply(self.center),
            corners: self.corners.map(|c| t.apply(c)),
            case: self.case,
        }
    }

    /// Area of the corner quadrilateral in UV units (shoelace formula, in f64 about the
    /// centre so that footprints far from the origin keep their precision).
    pub fn area(&self) -> f32 {
        let c = self.center.as_dvec2();
        let k = self.corners.map(|p| p.as_dvec2() - c);
        let mut a = 0.0;
        for i in 0..4 {
            let (p, q) = (k[i], k[(i + 1) % 4]);
            a += p.x * q.y - q.x * p.y;
        }
        (0.5 * a.abs()) as f32
    }
}

/// Builds the footprint of a pixel from its bundle.
///
/// `rays[0]` is the centre ray, `rays[1..5]` the corner rays in raster order;
/// `corners[i]` is the hit of `rays[i + 1]` (same UV set as `center`), `None` on a miss.
/// Always finite.
///
/// A corner is used when it hit the centre's geometry and its UV agrees with the
/// centre's tangent-plane prediction ([`validity`]). Four good corners give the measured
/// quad ([`BundleCase::FourCorners`]); three complete a parallelogram; two neighbours are
/// mirrored through the centre; otherwise (one, none, or a diagonal pair) the missing
/// corner rays are intersected with the centre's tangent plane ([`tangent_plane`]), and
/// where that is impossible (plane parallel to the rays, ray running away from it) the
/// corner comes from `spread` ([`BundleCase::CameraApprox`]).
pub fn from_bundle(
    rays: &[Ray; 5],
    center: &CenterSurface,
    corners: &[Option<SurfaceSample>; 4],
    spread: CameraSpread,
) -> UvFootprint {
    bundle::footprint(rays, center, corners, spread)
}

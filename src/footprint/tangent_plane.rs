//! Reconstructing a missing corner from the centre hit alone: the corner ray meets the
//! centre's tangent plane (Igehy 1999, "Tracing ray differentials"; pbrt-v4
//! `SurfaceInteraction::ComputeDifferentials`), and when that plane is parallel to the
//! rays, a camera-spread approximation (pbrt-v4 `Camera::Approximate_dp_dxy`, which
//! offsets the hit by the camera's minimum differentials).

use super::jacobian::UvMap;
use super::{CameraSpread, CenterSurface};
use crate::ray::Ray;
use glam::{DVec2, DVec3};

/// Below this `|cos|` between the centre ray and the normal the plane counts as
/// parallel to the ray and only the camera approximation is used.
pub const PARALLEL_COS: f64 = 1e-4;
/// Grazing clamp: a reconstructed corner lies at most `m / GRAZING_COS` from the centre
/// hit, `m` being the corner ray's distance from the centre hit measured across the
/// ray (at the centre's distance). That is the tangent-plane offset at an incidence of
/// `acos(1/64)` = 89.1 degrees: elongation beyond 64:1 is cut, so a ray that meets the
/// plane almost edge-on cannot stretch the footprint over the whole texture.
pub const GRAZING_COS: f64 = 1.0 / 64.0;

/// Offset signs (raster x, raster y) of the corners in raster order (x,y), (x+1,y), (x+1,y+1), (x,y+1).
const CORNER_SIGNS: [(f64, f64); 4] = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];

/// The local geometry shared by all corner reconstructions of one bundle.
pub struct Plane<'a> {
    center: &'a CenterSurface,
    map: &'a UvMap,
    p: DVec3,
    /// Unit normal (either orientation); `None` if neither the normal nor
    /// `dp/du x dp/dv` gives one.
    n: Option<DVec3>,
    /// Whether the centre ray is (near) parallel to the plane.
    parallel: bool,
    /// Distance from the centre ray's origin to the centre hit.
    dist: f64,
    /// Camera-approximation half-extent and axes.
    half: f64,
    ex: DVec3,
    ey: DVec3,
}

/// A reconstructed corner UV and whether it needed the camera approximation.
#[derive(Clone, Copy, Debug)]
pub struct Reconstructed {
    /// The corner's UV.
    pub uv: DVec2,
    /// True when the plane intersection failed and the camera spread was used.
    pub camera: bool,
}

impl<'a> Plane<'a> {
    /// Prepares the plane of `center` for the bundle `rays`.
    pub fn new(
        rays: &[Ray; 5],
        center: &'a CenterSurface,
        map: &'a UvMap,
        spread: CameraSpread,
    ) -> Self {
        let p = center.sample.position.as_dvec3();
        let n = unit(center.normal.as_dvec3())
            .or_else(|| unit(center.dpdu.as_dvec3().cross(center.dpdv.as_dvec3())));
        let o = rays[0].org.as_dvec3();
        let d = unit(rays[0].dir.as_dvec3()).unwrap_or(DVec3::Z);
        let parallel = n.is_none_or(|n| n.dot(d).abs() < PARALLEL_COS);
        let dist = if p.is_finite() && o.is_finite() { (p - o).length() } else { 0.0 };
        let size = f64::from(spread.pixel_size).max(0.0);
        let angle = f64::from(spread.pixel_angle).max(0.0);
        let half = 0.5 * (size + dist * angle);
        let half = if half.is_finite() { half } else { 0.0 };
        let (ex, ey) = camera_axes(rays, d, dist);
        Self { center, map, p, n, parallel, dist, half, ex, ey }
    }

    /// The UV of corner `k` (0..4) of the bundle.
    pub fn corner(&self, rays: &[Ray; 5], k: usize) -> Reconstructed {
        let world = if self.parallel { None } else { self.intersect(&rays[k + 1]) };
        let (off, camera) = match world {
            Some(q) => (self.grazing_clamp(&rays[k + 1], q - self.p), false),
            None => {
                let (sx, sy) = CORNER_SIGNS[k];
                (self.half * (sx * self.ex + sy * self.ey), true)
            }
        };
        // Keep only the in-plane part: the UV map is a least-squares inverse anyway, and
        // this makes the camera offsets (perpendicular to the ray) lie on the surface.
        let off = match self.n {
            Some(n) => off - n * n.dot(off),
            None => off,
        };
        let uv = self.center.sample.uv.as_dvec2() + self.map.uv_offset(off);
        Reconstructed { uv, camera }
    }

    /// Limits a tangent-plane offset of the corner `ray` (see [`GRAZING_COS`]).
    fn grazing_clamp(&self, ray: &Ray, off: DVec3) -> DVec3 {
        let across = match unit(ray.dir.as_dvec3()) {
            Some(d) => (ray.org.as_dvec3() + d * self.dist - self.p).length(),
            None => 0.0,
        };
        let limit = across / GRAZING_COS;
        let len = off.length();
        if !limit.is_finite() {
            DVec3::ZERO
        } else if len > limit {
            off * (limit / len)
        } else {
            off
        }
    }

    /// Where `ray` meets the plane; `None` if it does not (or not in front of it).
    fn intersect(&self, ray: &Ray) -> Option<DVec3> {
        let n = self.n?;
        let o = ray.org.as_dvec3();
        let d = unit(ray.dir.as_dvec3())?;
        if !o.is_finite() || !self.p.is_finite() {
            return None;
        }
        // Orient the normal towards the far side as seen from this ray's origin.
        let num = n.dot(self.p - o);
        let s = if num >= 0.0 { 1.0 } else { -1.0 };
        let (num, cos) = (s * num, s * n.dot(d));
        // The origin lies on the plane, or the ray runs away from it (past the horizon
        // of a silhouette): no intersection, use the camera approximation.
        if num <= 0.0 || cos <= 0.0 {
            return None;
        }
        let t = num / cos;
        let q = o + d * t;
        q.is_finite().then_some(q)
    }
}

fn unit(v: DVec3) -> Option<DVec3> {
    let l = v.length();
    (l > 0.0 && l.is_finite()).then(|| v / l)
}

/// Two unit axes perpendicular to the centre direction `d`, along the bundle's raster x
/// and y (measured from the corner rays at distance `dist`), or any perpendicular pair
/// when the corner rays carry no direction information.
fn camera_axes(rays: &[Ray; 5], d: DVec3, dist: f64) -> (DVec3, DVec3) {
    let at = |r: &Ray| {
        let dir = unit(r.dir.as_dvec3()).unwrap_or(d);
        r.org.as_dvec3() + dir * dist
    };
    let q: Vec<DVec3> = rays[1..].iter().map(at).collect();
    let gx = (q[1] - q[0]) + (q[2] - q[3]);
    let gy = (q[3] - q[0]) + (q[2] - q[1]);
    let perp = |v: DVec3| v - d * d.dot(v);
    let ex = unit(perp(gx)).unwrap_or_else(|| d.any_orthonormal_vector());
    let ey = unit(perp(gy) - ex * ex.dot(perp(gy))).unwrap_or_else(|| d.cross(ex));
    (ex, ey)
}

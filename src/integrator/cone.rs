//! Ray cones: texture footprints beyond the first hit (Akenine-Moeller et al. 2019,
//! "Texture Level of Detail Strategies for Real-Time Ray Tracing", Ray Tracing Gems
//! chapter 20, and Akenine-Moeller et al. 2021, "Improved Shader and Texture Level of
//! Detail Using Ray Cones", JCGT 10(1)).
//!
//! A cone is a width `w` (world units, at the current hit) and a spread angle `beta`
//! (radians, full angle; positive diverges). The formulas used:
//! - Primary hit: `w_0` = the pixel's footprint width at the hit (from the bundle:
//!   `sqrt` of its world-space area), `beta_0` = the camera's angle per pixel.
//! - Travel over distance `t`: `w' = w + beta t` (small-angle form of
//!   `w + 2 t tan(beta / 2)`, as in both papers).
//! - At a surface, the outgoing spread is `beta' = beta + 2 kappa w + beta_r`:
//!   curvature `kappa` (1 / radius, positive for convex) turns the normal by `kappa w`
//!   across the footprint and a reflection doubles that (the 2019 chapter's `2 beta_c`);
//!   `beta_r` widens the cone for a rough lobe. This crate uses `beta_r = alpha`
//!   (alpha = roughness^2, roughly the angular half-width of the GGX half-vector lobe;
//!   the 2021 paper also widens by roughness, its exact term is not reproduced here).
//!   A mirror (alpha ~ 0) on a plane (kappa = 0) keeps `beta`, so the reflected
//!   footprint equals that of the mirrored camera: `w = beta_0 (t_1 + t_2)` for a
//!   pinhole camera, tested in `tests` against the reflected pixel corner rays.
//! - Curvature of a triangle from its vertex normals: for each edge `e = p_b - p_a`,
//!   `kappa_e = (n_b - n_a) . e / |e|^2`; the mean over the three edges.
//! - Footprint on the surface: the cone's cross-section, a square of side `w`
//!   perpendicular to the ray, projected along the ray onto the tangent plane
//!   (side vectors `o_k = (w / 2) (e_k - d (e_k . n) / (d . n))` for `e_1, e_2`
//!   orthonormal to the ray direction `d`), mapped to UV through the inverse of the
//!   triangle's `(dP/du, dP/dv)`: the same quad corners the primary bundle would give,
//!   fed to the same SAT filter.

use crate::footprint::{BundleCase, UvFootprint};
use glam::{Vec2, Vec3};

/// A ray cone (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayCone {
    /// Width at the current point (world units).
    pub width: f32,
    /// Spread angle (radians, full angle).
    pub spread: f32,
}

impl RayCone {
    /// The cone after travelling `t` world units.
    pub fn travel(&self, t: f32) -> RayCone {
        RayCone { width: (self.width + self.spread * t).abs(), spread: self.spread }
    }

    /// The cone leaving a surface with curvature `kappa` and GGX `alpha`.
    pub fn scatter(&self, kappa: f32, alpha: f32) -> RayCone {
        let spread = self.spread + 2.0 * kappa * self.width + alpha.max(0.0);
        RayCone { width: self.width, spread: if spread.is_finite() { spread } else { 0.0 } }
    }
}

/// Mean curvature estimate of a triangle from positions `p` and unit vertex normals `n`.
pub fn triangle_curvature(p: [Vec3; 3], n: [Vec3; 3]) -> f32 {
    let mut k = 0.0;
    for (a, b) in [(0, 1), (1, 2), (2, 0)] {
        let e = p[b] - p[a];
        let l2 = e.length_squared();
        if l2 > 0.0 {
            k += (n[b] - n[a]).dot(e) / l2;
        }
    }
    let k = k / 3.0;
    if k.is_finite() {
        k
    } else {
        0.0
    }
}

/// The UV footprint of a cone of `width` arriving along unit `dir` at a point with UV
/// `uv`, unit geometric normal `ng` and triangle derivatives `dpdu`, `dpdv`; a point
/// footprint where the mapping is degenerate or the ray grazes.
pub fn uv_footprint(
    width: f32,
    dir: Vec3,
    uv: Vec2,
    ng: Vec3,
    dpdu: Vec3,
    dpdv: Vec3,
) -> UvFootprint {
    let d_n = dir.dot(ng);
    if width <= 0.0 || !width.is_finite() || d_n.abs() < 1e-4 {
        return UvFootprint::point(uv);
    }
    let (e1, e2) = crate::shading::bsdf_sample::basis(dir);
    let h = 0.5 * width;
    let side = |e: Vec3| (e - dir * (e.dot(ng) / d_n)) * h;
    let (o1, o2) = (side(e1), side(e2));
    // Solve o = a dpdu + b dpdv in the least-squares sense (normal equations).
    let (uu, uv_, vv) = (dpdu.dot(dpdu), dpdu.dot(dpdv), dpdv.dot(dpdv));
    let det = uu * vv - uv_ * uv_;
    if det.abs() <= f32::EPSILON * uu * vv || !det.is_finite() || det == 0.0 {
        return UvFootprint::point(uv);
    }
    let to_uv = |o: Vec3| {
        let (pu, pv) = (o.dot(dpdu), o.dot(dpdv));
        Vec2::new((vv * pu - uv_ * pv) / det, (uu * pv - uv_ * pu) / det)
    };
    let (a, b) = (to_uv(o1), to_uv(o2));
    let corners = [uv - a - b, uv + a - b, uv + a + b, uv - a + b];
    if corners.iter().all(|c| c.is_finite()) {
        UvFootprint { center: uv, corners, case: BundleCase::FourCorners }
    } else {
        UvFootprint::point(uv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_plane_footprint_is_the_mirrored_cameras() {
        // Pinhole at height 2 over a mirror plane y = 0, looking down at 45 degrees; the
        // reflected rays hit a textured wall z = -6 (UV = (x, y) in metres). One pixel
        // spans `beta` radians. The analytic footprint: reflect the pixel's corner rays
        // (the mirrored camera at y = -2) and intersect them with the wall.
        let eye = Vec3::new(0.0, 2.0, 0.0);
        let dir = Vec3::new(0.0, -1.0, -1.0).normalize();
        let beta = 0.002f32;
        // Mirror hit.
        let t1 = eye.y / -dir.y;
        let p1 = eye + dir * t1;
        let refl = Vec3::new(dir.x, -dir.y, dir.z);
        let t2 = (p1.z + 6.0) / -refl.z;
        let p2 = p1 + refl * t2;
        // Cone: primary width beta t1 (pinhole), mirror: kappa = 0, alpha = 0.
        let cone = RayCone { width: beta * t1, spread: beta }.scatter(0.0, 0.0).travel(t2);
        assert!((cone.width - beta * (t1 + t2)).abs() < 1e-6);
        let ng = Vec3::Z;
        let fp = uv_footprint(cone.width, refl, Vec2::new(p2.x, p2.y), ng, Vec3::X, Vec3::Y);
        // Analytic: corner rays of a beta x beta pixel from the mirrored eye.
        let virt = Vec3::new(0.0, -2.0, 0.0);
        let vd = (p2 - virt).normalize();
        let (e1, e2) = crate::shading::bsdf_sample::basis(vd);
        let h = (0.5 * beta).tan();
        let corner = |s1: f32, s2: f32| {
            let d = vd + (e1 * s1 + e2 * s2) * h;
            let t = (-6.0 - virt.z) / d.z;
            let p = virt + d * t;
            Vec2::new(p.x, p.y)
        };
        let quad = UvFootprint {
            center: Vec2::new(p2.x, p2.y),
            corners: [corner(-1., -1.), corner(1., -1.), corner(1., 1.), corner(-1., 1.)],
            case: BundleCase::FourCorners,
        };
        let (a, b) = (fp.area(), quad.area());
        assert!((a - b).abs() < 0.01 * b, "cone {a} vs analytic {b}");
        // And the stretch along the wall's y (grazing 45 degrees) matches too.
        let ext = |f: &UvFootprint| {
            let ys = f.corners.map(|c| c.y);
            ys.iter().cloned().fold(f32::MIN, f32::max)
                - ys.iter().cloned().fold(f32::MAX, f32::min)
        };
        assert!((ext(&fp) - ext(&quad)).abs() < 0.02 * ext(&quad));
    }

    #[test]
    fn curvature_of_a_sphere_patch_and_convex_reflection_widens() {
        // Three points on a unit sphere with their exact normals: kappa ~ 1.
        let p = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.1, 0.0, 0.995).normalize(),
            Vec3::new(0.0, 0.1, 0.995).normalize(),
        ];
        let k = triangle_curvature(p, p);
        assert!((k - 1.0).abs() < 0.01, "{k}");
        let flat = triangle_curvature(p, [Vec3::Z; 3]);
        assert_eq!(flat, 0.0);
        let c = RayCone { width: 0.01, spread: 0.001 }.scatter(k, 0.0);
        assert!((c.spread - (0.001 + 0.02 * k)).abs() < 1e-6);
    }

    #[test]
    fn degenerate_inputs_give_point_footprints() {
        let uv = Vec2::new(0.3, 0.4);
        assert_eq!(
            uv_footprint(0.1, Vec3::X, uv, Vec3::Z, Vec3::X, Vec3::Y),
            UvFootprint::point(uv)
        );
        assert_eq!(
            uv_footprint(0.1, -Vec3::Z, uv, Vec3::Z, Vec3::ZERO, Vec3::Y),
            UvFootprint::point(uv)
        );
        assert_eq!(
            uv_footprint(f32::NAN, -Vec3::Z, uv, Vec3::Z, Vec3::X, Vec3::Y),
            UvFootprint::point(uv)
        );
    }
}

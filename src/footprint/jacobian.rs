//! The UV Jacobian of a triangle: `dp/du`, `dp/dv` from its positions and UVs, and the
//! inverse map from a world-space offset in the tangent plane to a UV offset.

use glam::{DVec2, DVec3, Vec2, Vec3};

/// Offsets beyond this many UV units are clamped (pbrt-v4 clamps its UV derivatives to
/// `±1e8`; a million texture periods is already far past any useful footprint).
pub const MAX_UV_OFFSET: f64 = 1e6;

/// `dp/du` and `dp/dv` of the triangle `p` with texture coordinates `uv`, solving
/// `p_i - p_2 = (u_i - u_2) dp/du + (v_i - v_2) dp/dv` for `i = 0, 1` (pbrt-v4
/// `Triangle::InteractionFromIntersection`, in f64).
///
/// A degenerate UV mapping (collinear or coincident UVs, or positions that make the
/// result non-finite or `dp/du x dp/dv` vanish) returns two zero vectors, meaning "no
/// UV mapping": footprints then rely on the measured corners or collapse to the centre,
/// and never become NaN or infinite.
pub fn triangle_dpdu_dpdv(p: [Vec3; 3], uv: [Vec2; 3]) -> (Vec3, Vec3) {
    let [p0, p1, p2] = p.map(|v| v.as_dvec3());
    let [t0, t1, t2] = uv.map(|v| v.as_dvec2());
    let (duv02, duv12) = (t0 - t2, t1 - t2);
    let (dp02, dp12) = (p0 - p2, p1 - p2);
    let det = duv02.x * duv12.y - duv02.y * duv12.x;
    let scale = duv02.length_squared() + duv12.length_squared();
    // Relative test: UV triangles may legitimately be tiny (atlases), but a determinant
    // that is round-off relative to the UV edge lengths means collinear UVs.
    if !det.is_finite() || !scale.is_finite() || det.abs() <= 1e-10 * scale {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    let inv = 1.0 / det;
    let dpdu = (duv12.y * dp02 - duv02.y * dp12) * inv;
    let dpdv = (duv02.x * dp12 - duv12.x * dp02) * inv;
    let (du, dv) = (dpdu.as_vec3(), dpdv.as_vec3());
    if !du.is_finite() || !dv.is_finite() || du.cross(dv).length_squared() == 0.0 {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    (du, dv)
}

/// The least-squares inverse of `[dp/du dp/dv]`: world offsets to UV offsets.
#[derive(Clone, Copy, Debug)]
pub struct UvMap {
    dpdu: DVec3,
    dpdv: DVec3,
    /// `(J^T J)^-1` as (a00, a01, a11), `None` when the Jacobian is degenerate.
    inv: Option<(f64, f64, f64)>,
}

impl UvMap {
    /// The map for a triangle's `dp/du`, `dp/dv`.
    pub fn new(dpdu: Vec3, dpdv: Vec3) -> Self {
        let (dpdu, dpdv) = (dpdu.as_dvec3(), dpdv.as_dvec3());
        let a00 = dpdu.length_squared();
        let a01 = dpdu.dot(dpdv);
        let a11 = dpdv.length_squared();
        let det = a00 * a11 - a01 * a01;
        let inv = if det.is_finite() && det > 1e-12 * a00 * a11 && det > 0.0 {
            Some((a11 / det, -a01 / det, a00 / det))
        } else {
            None
        };
        Self { dpdu, dpdv, inv }
    }

    /// Whether the Jacobian cannot be inverted (no UV mapping known).
    pub fn is_degenerate(&self) -> bool {
        self.inv.is_none()
    }

    /// The UV offset whose image under the Jacobian is closest to `d` (normal equations,
    /// as pbrt-v4's `SurfaceInteraction::ComputeDifferentials`); zero when degenerate,
    /// clamped to [`MAX_UV_OFFSET`].
    pub fn uv_offset(&self, d: DVec3) -> DVec2 {
        let Some((i00, i01, i11)) = self.inv else { return DVec2::ZERO };
        let (b0, b1) = (self.dpdu.dot(d), self.dpdv.dot(d));
        let r = DVec2::new(i00 * b0 + i01 * b1, i01 * b0 + i11 * b1);
        if r.is_finite() {
            r.clamp(DVec2::splat(-MAX_UV_OFFSET), DVec2::splat(MAX_UV_OFFSET))
        } else {
            DVec2::ZERO
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn affine_uv_mapping_recovers_its_axes() {
        // p = (2u, 3v, u + v): dp/du = (2, 0, 1), dp/dv = (0, 3, 1).
        let uv = [Vec2::new(0.1, 0.2), Vec2::new(0.7, 0.3), Vec2::new(0.2, 0.9)];
        let p = uv.map(|t| Vec3::new(2.0 * t.x, 3.0 * t.y, t.x + t.y));
        let (du, dv) = triangle_dpdu_dpdv(p, uv);
        assert!((du - Vec3::new(2.0, 0.0, 1.0)).length() < 1e-5, "{du}");
        assert!((dv - Vec3::new(0.0, 3.0, 1.0)).length() < 1e-5, "{dv}");
        let map = UvMap::new(du, dv);
        let off = map.uv_offset(DVec3::new(2.0 * 0.25, 3.0 * -0.5, 0.25 - 0.5));
        assert!((off - DVec2::new(0.25, -0.5)).length() < 1e-5, "{off}");
    }

    #[test]
    fn degenerate_uvs_give_zero_and_a_degenerate_map() {
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
        for uv in [
            [Vec2::ZERO; 3],
            [Vec2::ZERO, Vec2::new(1.0, 1.0), Vec2::new(2.0, 2.0)],
            [Vec2::ZERO, Vec2::new(f32::NAN, 0.0), Vec2::Y],
        ] {
            let (du, dv) = triangle_dpdu_dpdv(p, uv);
            assert_eq!((du, dv), (Vec3::ZERO, Vec3::ZERO));
            let map = UvMap::new(du, dv);
            assert!(map.is_degenerate());
            assert_eq!(map.uv_offset(DVec3::ONE), DVec2::ZERO);
        }
        // Degenerate positions with fine UVs: dp/du x dp/dv vanishes.
        let flat = triangle_dpdu_dpdv([Vec3::ZERO; 3], [Vec2::ZERO, Vec2::X, Vec2::Y]);
        assert_eq!(flat, (Vec3::ZERO, Vec3::ZERO));
    }
}

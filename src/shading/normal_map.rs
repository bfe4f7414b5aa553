//! Tangent-space normal mapping (glTF 2.0 specification, section 3.9.3 and 3.7.2.1:
//! tangent `xyz` with the bitangent's sign in `w`, `B = cross(N, T) * w`).

use glam::{Vec3, Vec4};

/// The perturbed unit normal for unit shading normal `n`, tangent `tangent`
/// (world `xyz`, handedness `w`) and the map's scaled tangent-space normal `ts`.
///
/// The tangent is made orthogonal to `n` first (Gram-Schmidt), since interpolated
/// frames are not. A degenerate tangent or map value leaves `n` unchanged.
pub fn perturb(n: Vec3, tangent: Vec4, ts: Vec3) -> Vec3 {
    let t = tangent.truncate();
    let t = (t - n * n.dot(t)).normalize_or_zero();
    if t == Vec3::ZERO || !ts.is_finite() {
        return n;
    }
    let sign = if tangent.w < 0.0 { -1.0 } else { 1.0 };
    let b = n.cross(t) * sign;
    let p = (t * ts.x + b * ts.y + n * ts.z).normalize_or_zero();
    if p == Vec3::ZERO {
        n
    } else {
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_map_keeps_the_normal_and_tilts_follow_the_frame() {
        let n = Vec3::Z;
        let t = Vec4::new(1.0, 0.0, 0.0, 1.0);
        assert_eq!(perturb(n, t, Vec3::Z), n);
        let p = perturb(n, t, Vec3::new(1.0, 0.0, 1.0));
        assert!((p - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-6);
        // Negative handedness flips the bitangent.
        let p = perturb(n, Vec4::new(1.0, 0.0, 0.0, -1.0), Vec3::new(0.0, 1.0, 1.0));
        assert!(p.y < 0.0);
        // Degenerate tangent: unchanged.
        assert_eq!(perturb(n, Vec4::new(0.0, 0.0, 1.0, 1.0), Vec3::X), n);
    }
}

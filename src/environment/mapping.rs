//! The equirectangular (latitude-longitude) convention of environment maps.
//!
//! A world direction `(x, y, z)` with +Y up looks up
//! `u = 0.5 + atan2(x, -z) / (2 pi)`, `v = acos(y) / pi`, with `u, v` in `[0, 1]`,
//! `v = 0` the top row (straight up) and `u` growing to the right. So the image centre
//! is seen looking along -Z (glTF's default camera direction), +X is at `u = 0.75` and
//! -X at `u = 0.25`; the seam `u = 0 = 1` is behind the default camera (+Z).
//!
//! Inverse: `phi = 2 pi (u - 0.5)`, `theta = pi v`,
//! `(x, y, z) = (sin theta sin phi, cos theta, -sin theta cos phi)`.
//!
//! The solid angle of `du dv` is `2 pi^2 sin(theta) du dv`, the Jacobian that turns a
//! density in `(u, v)` into one per steradian.

use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// `(u, v)` of unit direction `d` (any length > 0 works; `u` is 0.5 for the poles).
pub fn direction_to_uv(d: Vec3) -> Vec2 {
    let len = d.length();
    let y = if len > 0.0 { (d.y / len).clamp(-1.0, 1.0) } else { 1.0 };
    let u = 0.5 + d.x.atan2(-d.z) / TAU;
    // atan2 returns [-pi, pi]: u in [0, 1]; 1 is folded onto 0 (same column).
    let u = if u >= 1.0 { 0.0 } else { u.max(0.0) };
    Vec2::new(u, y.acos() / PI)
}

/// The unit direction seen at `(u, v)`.
pub fn uv_to_direction(uv: Vec2) -> Vec3 {
    let phi = TAU * (uv.x - 0.5);
    let theta = PI * uv.y;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// A rotation of the environment by an angle about +Y (right-handed: +X turns towards
/// -Z for a positive angle). What the map shows in its direction `m` is seen in world
/// direction `R_y(angle) m`; a lookup turns the world direction into the map's frame
/// with the inverse ([`Rotation::to_map`]). So `--env-rotate 90` brings the map's +X
/// (`u = 0.75`) to the world's -Z, in front of the default camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotation {
    cos: f32,
    sin: f32,
}

impl Rotation {
    /// The rotation by `degrees` about +Y.
    pub fn from_degrees(degrees: f32) -> Self {
        let (sin, cos) = degrees.to_radians().sin_cos();
        Self { cos, sin }
    }

    /// No rotation.
    pub const IDENTITY: Rotation = Rotation { cos: 1.0, sin: 0.0 };

    /// Rotates a world direction into the map's frame (the inverse of
    /// [`Rotation::to_world`]).
    pub fn to_map(&self, d: Vec3) -> Vec3 {
        Vec3::new(self.cos * d.x - self.sin * d.z, d.y, self.sin * d.x + self.cos * d.z)
    }

    /// Rotates a direction of the map's frame into the world: `R_y(angle) d`, which
    /// takes +X to `(cos a, 0, -sin a)`.
    pub fn to_world(&self, d: Vec3) -> Vec3 {
        Vec3::new(self.cos * d.x + self.sin * d.z, d.y, -self.sin * d.x + self.cos * d.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec2, b: Vec2) -> bool {
        (a - b).abs().max_element() < 1e-6
    }

    #[test]
    fn documented_directions() {
        assert!(close(direction_to_uv(-Vec3::Z), Vec2::new(0.5, 0.5)));
        assert!(close(direction_to_uv(Vec3::X), Vec2::new(0.75, 0.5)));
        assert!(close(direction_to_uv(-Vec3::X), Vec2::new(0.25, 0.5)));
        assert!(close(direction_to_uv(Vec3::Z), Vec2::new(0.0, 0.5)));
        assert_eq!(direction_to_uv(Vec3::Y).y, 0.0);
        assert!((direction_to_uv(-Vec3::Y).y - 1.0).abs() < 1e-6);
        // 45 degrees up, looking along -Z: a quarter down from the top.
        assert!(close(direction_to_uv(Vec3::new(0.0, 1.0, -1.0)), Vec2::new(0.5, 0.25)));
    }

    #[test]
    fn round_trip() {
        for i in 0..64 {
            for j in 1..32 {
                let uv = Vec2::new((i as f32 + 0.5) / 64.0, j as f32 / 32.0);
                let d = uv_to_direction(uv);
                assert!((d.length() - 1.0).abs() < 1e-5);
                assert!(close(direction_to_uv(d), uv), "{uv} -> {d} -> {}", direction_to_uv(d));
            }
        }
    }

    #[test]
    fn rotation_about_y() {
        let r = Rotation::from_degrees(90.0);
        assert!((r.to_world(Vec3::X) - -Vec3::Z).length() < 1e-6);
        assert!(
            (r.to_map(r.to_world(Vec3::new(0.3, 0.5, -0.8))) - Vec3::new(0.3, 0.5, -0.8)).length()
                < 1e-6
        );
        assert_eq!(Rotation::IDENTITY.to_map(Vec3::X), Vec3::X);
    }
}

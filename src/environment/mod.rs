//! Environment light: an HDR equirectangular map surrounding the scene.
//!
//! [`mapping`] is the direction <-> `(u, v)` convention (documented and tested there),
//! [`sampling`] the importance sampling from a summed-area table of luminance x
//! sin(theta), [`load()`] reads OpenEXR (the `exr` crate, which decodes every OpenEXR
//! compression including DWAA/DWAB) and Radiance `.hdr` (the `image` crate).
//!
//! Light leaving the map is `intensity x texel`, piecewise constant per texel (the same
//! model the sampling density is built on). The background a camera sees is the map
//! averaged over the pixel's footprint on it, with an RGB summed-area table: a pixel
//! that covers many texels gets their mean, so a high-resolution map does not alias.

pub mod load;
pub mod mapping;
pub mod sampling;

pub use load::{load, EnvironmentError};
pub use mapping::{direction_to_uv, uv_to_direction, Rotation};
pub use sampling::{EnvDistribution, LUMINANCE};

use crate::texture::sat::SummedAreaTable;
use crate::texture::{TexelImage, Texels, WrapMode};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// A direction sampled from the environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSample {
    /// Unit world direction towards the environment.
    pub dir: Vec3,
    /// Radiance arriving from that direction.
    pub radiance: Vec3,
    /// Density of `dir` per steradian.
    pub pdf: f32,
}

/// An environment map ready to light and be seen: texels, a filtering table and the
/// sampling distribution.
#[derive(Clone, Debug)]
pub struct Environment {
    name: String,
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
    radiance_sat: SummedAreaTable,
    distribution: Option<EnvDistribution>,
    intensity: f32,
    rotation: Rotation,
}

impl Environment {
    /// An environment from `width x height` linear RGB texels (rows top to bottom),
    /// scaled by `intensity` and turned by `rotation`. Negative and non-finite texels
    /// are taken as 0.
    pub fn from_texels(
        name: impl Into<String>,
        width: u32,
        height: u32,
        mut texels: Vec<Vec3>,
        intensity: f32,
        rotation: Rotation,
    ) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        texels.resize(width as usize * height as usize, Vec3::ZERO);
        for t in &mut texels {
            *t = Vec3::select(t.is_finite_mask(), t.max(Vec3::ZERO), Vec3::ZERO);
        }
        let intensity = if intensity.is_finite() { intensity.max(0.0) } else { 0.0 };
        let flat: Vec<f32> = texels.iter().flat_map(|t| t.to_array()).collect();
        let image = TexelImage { width, height, channels: 3, texels: Texels::F32(flat.into()) };
        let radiance_sat = SummedAreaTable::new(&image);
        let distribution =
            if intensity > 0.0 { EnvDistribution::new(width, height, &texels) } else { None };
        Self {
            name: name.into(),
            width,
            height,
            texels,
            radiance_sat,
            distribution,
            intensity,
            rotation,
        }
    }

    /// A constant environment of `radiance` (the white furnace, the default sky):
    /// a 64 x 32 map, so the sampling density follows `sin(theta)` row by row.
    pub fn uniform(radiance: Vec3) -> Self {
        let (w, h) = (64, 32);
        let texels = vec![radiance; (w * h) as usize];
        Self::from_texels("uniform", w, h, texels, 1.0, Rotation::IDENTITY)
    }

    /// Where it came from.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Map size in texels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Map coordinates of world direction `d` (after the rotation).
    pub fn uv(&self, d: Vec3) -> Vec2 {
        direction_to_uv(self.rotation.to_map(d))
    }

    fn texel(&self, uv: Vec2) -> Vec3 {
        let i = ((uv.x * self.width as f32) as u32).min(self.width - 1);
        let j = ((uv.y * self.height as f32) as u32).min(self.height - 1);
        self.texels[(j * self.width + i) as usize]
    }

    /// Radiance arriving from world direction `d` (the texel it points at).
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        self.texel(self.uv(d)) * self.intensity
    }

    /// Radiance averaged over the footprint of a pixel: the box around the map
    /// positions of its centre direction and four corner directions (u unwrapped
    /// around the centre's; a footprint around a pole spans every column).
    pub fn radiance_filtered(&self, center: Vec3, corners: &[Vec3; 4]) -> Vec3 {
        let c = self.uv(center);
        let (mut lo, mut hi) = (c, c);
        for d in corners {
            let mut p = self.uv(*d);
            p.x -= (p.x - c.x).round();
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if hi.x - lo.x > 0.5 {
            (lo.x, hi.x) = (0.0, 1.0);
        }
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        // Smaller than a texel: the texel itself (the box query's point limit).
        let a = self.radiance_sat.box_average(
            f64::from(lo.x) * w,
            f64::from(lo.y) * h,
            f64::from(hi.x) * w,
            f64::from(hi.y) * h,
            WrapMode::Repeat,
            WrapMode::ClampToEdge,
        );
        Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32) * self.intensity
    }

    /// Draws a direction proportionally to luminance x solid angle from two uniform
    /// numbers; `None` for a black environment.
    pub fn sample(&self, r: Vec2) -> Option<EnvSample> {
        let dist = self.distribution.as_ref()?;
        let s = dist.sample(r);
        let sin_theta = (PI * s.uv.y).sin();
        let pdf = sampling::uv_pdf_to_solid_angle(s.pdf_uv, sin_theta);
        if pdf <= 0.0 || !pdf.is_finite() {
            return None;
        }
        let dir = self.rotation.to_world(uv_to_direction(s.uv));
        let (i, j) = s.texel;
        let radiance = self.texels[(j * self.width + i) as usize] * self.intensity;
        Some(EnvSample { dir, radiance, pdf })
    }

    /// The density per steradian with which [`Environment::sample`] returns world
    /// direction `d` (0 for a black environment).
    pub fn pdf(&self, d: Vec3) -> f32 {
        let Some(dist) = self.distribution.as_ref() else { return 0.0 };
        let m = self.rotation.to_map(d).normalize_or_zero();
        let sin_theta = (1.0 - m.y * m.y).max(0.0).sqrt();
        sampling::uv_pdf_to_solid_angle(dist.pdf_uv(direction_to_uv(m)), sin_theta)
    }

    /// Whether any light comes from the environment.
    pub fn is_black(&self) -> bool {
        self.distribution.is_none()
    }

    /// Mean radiance over the sphere (each texel weighted by its solid angle).
    pub fn mean_radiance(&self) -> Vec3 {
        let mut sum = Vec3::ZERO;
        let mut wsum = 0.0;
        for j in 0..self.height {
            let s = (PI * (j as f32 + 0.5) / self.height as f32).sin();
            let row = &self.texels[(j * self.width) as usize..((j + 1) * self.width) as usize];
            sum += row.iter().copied().sum::<Vec3>() * s;
            wsum += s * self.width as f32;
        }
        sum / wsum.max(f32::MIN_POSITIVE) * self.intensity
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 8x4 map, black except texel (6, 1): map direction around +X, above the horizon.
    fn patch_map() -> Environment {
        let mut t = vec![Vec3::ZERO; 32];
        t[8 + 6] = Vec3::new(10.0, 5.0, 1.0);
        Environment::from_texels("patch", 8, 4, t, 2.0, Rotation::IDENTITY)
    }

    #[test]
    fn lookup_follows_the_convention_rotation_and_intensity() {
        let e = patch_map();
        // Texel (6,1) covers u in [0.75, 0.875), v in [0.25, 0.5).
        let d = uv_to_direction(Vec2::new(0.8, 0.4));
        assert_eq!(e.radiance(d), Vec3::new(20.0, 10.0, 2.0));
        assert_eq!(e.radiance(-d), Vec3::ZERO);
        let rotated = Environment::from_texels(
            "r",
            8,
            4,
            e.texels.clone(),
            2.0,
            Rotation::from_degrees(90.0),
        );
        // Turned +90 about +Y: what was around +X is now around -Z.
        let r = Rotation::from_degrees(90.0).to_world(d);
        assert!(r.z < -0.5);
        assert_eq!(rotated.radiance(r), Vec3::new(20.0, 10.0, 2.0));
    }

    #[test]
    fn sampling_finds_the_patch_with_the_pdf_it_reports() {
        let e = patch_map();
        for k in 0..64 {
            let r = Vec2::new((k as f32 + 0.5) / 64.0, ((k * 37 % 64) as f32 + 0.5) / 64.0);
            let s = e.sample(r).unwrap();
            assert_eq!(s.radiance, Vec3::new(20.0, 10.0, 2.0));
            assert!((s.pdf - e.pdf(s.dir)).abs() <= 1e-4 * s.pdf);
            // pdf = 1 / solid angle of the texel, at the sample's own sin(theta).
            let theta = s.dir.y.acos();
            let want = 32.0 / (2.0 * PI * PI * theta.sin());
            assert!((s.pdf - want).abs() < 1e-3 * want, "{} vs {want}", s.pdf);
        }
        assert_eq!(e.pdf(-Vec3::X), 0.0);
        let black = Environment::from_texels("b", 2, 1, vec![], 1.0, Rotation::IDENTITY);
        assert!(black.is_black() && black.sample(Vec2::splat(0.5)).is_none());
    }

    #[test]
    fn filtered_background_averages_the_footprint() {
        let e = patch_map();
        let at = |u: f32, v: f32| uv_to_direction(Vec2::new(u, v));
        // A footprint covering texels 6..8 of row 1 exactly: (20 + 0) / 2.
        let f = e.radiance_filtered(
            at(0.8125, 0.375),
            &[at(0.75, 0.26), at(1.0 - 1e-6, 0.26), at(1.0 - 1e-6, 0.49), at(0.75, 0.49)],
        );
        assert!((f.x - 10.0).abs() < 0.1, "{f}");
        // A tiny footprint is the texel.
        let c = at(0.8, 0.4);
        assert_eq!(e.radiance_filtered(c, &[c; 4]), Vec3::new(20.0, 10.0, 2.0));
        // Across the seam u = 0: unwrapped, not the whole row.
        let s = e.radiance_filtered(
            at(0.0, 0.4),
            &[at(0.99, 0.3), at(0.01, 0.3), at(0.01, 0.45), at(0.99, 0.45)],
        );
        assert_eq!(s, Vec3::ZERO);
    }

    #[test]
    fn uniform_environment_is_exactly_constant() {
        let e = Environment::uniform(Vec3::ONE);
        let d = Vec3::new(0.3, -0.2, 0.9).normalize();
        assert_eq!(e.radiance(d), Vec3::ONE);
        let corners = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::Z];
        assert_eq!(e.radiance_filtered(d, &corners), Vec3::ONE);
        assert!((e.mean_radiance() - Vec3::ONE).abs().max_element() < 1e-6);
    }
}

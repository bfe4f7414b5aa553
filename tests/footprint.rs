//! Pixel footprints from 5-ray bundles: an obliquely viewed textured plane against the
//! analytic projection of the pixel, every fallback case from a constructed bundle, and
//! random/degenerate bundles that must stay finite.

use glam::{DMat3, DVec3, Vec2, Vec3};
use proptest::prelude::*;
use satrender::footprint::tangent_plane::GRAZING_COS;
use satrender::footprint::{
    from_bundle, triangle_dpdu_dpdv, BundleCase, CameraSpread, CenterSurface, SurfaceSample,
    UvFootprint,
};
use satrender::ray::Ray;
use satrender::scene::UvTransform;
use std::f32::consts::FRAC_PI_2;

/// The plane `p(u, v) = P0 + u A + v B` seen by a pinhole camera.
struct Scene {
    p0: DVec3,
    a: DVec3,
    b: DVec3,
    eye: DVec3,
    fwd: DVec3,
    right: DVec3,
    up: DVec3,
    w: f64,
    h: f64,
    tan: f64,
}

impl Scene {
    fn oblique() -> Self {
        let p0 = DVec3::new(0.2, -0.1, 0.0);
        // Non-orthogonal, unequal axes: UV is sheared and stretched on the plane.
        let a = DVec3::new(2.0, 0.3, 0.5);
        let b = DVec3::new(0.4, 1.5, 0.1);
        let eye = DVec3::new(0.5, -3.0, 2.5);
        let target = p0 + 0.5 * a + 0.5 * b;
        let fwd = (target - eye).normalize();
        let right = fwd.cross(DVec3::Z).normalize();
        let up = right.cross(fwd);
        Self { p0, a, b, eye, fwd, right, up, w: 640.0, h: 480.0, tan: (20f64).to_radians().tan() }
    }

    /// Ray direction through raster point (x, y); y grows downwards.
    fn dir(&self, x: f64, y: f64) -> DVec3 {
        let aspect = self.w / self.h;
        let sx = (2.0 * x / self.w - 1.0) * self.tan * aspect;
        let sy = (1.0 - 2.0 * y / self.h) * self.tan;
        self.fwd + sx * self.right + sy * self.up
    }

    /// Exact (u, v, t) where the ray through (x, y) meets the plane.
    fn solve(&self, x: f64, y: f64) -> DVec3 {
        let d = self.dir(x, y);
        DMat3::from_cols(self.a, self.b, -d).inverse() * (self.eye - self.p0)
    }

    fn ray(&self, x: f64, y: f64) -> Ray {
        Ray::new(self.eye.as_vec3(), self.dir(x, y).as_vec3())
    }

    fn sample(&self, x: f64, y: f64) -> SurfaceSample {
        let s = self.solve(x, y);
        let p = self.eye + self.dir(x, y) * s.z;
        SurfaceSample {
            geom_id: 7,
            prim_id: 0,
            position: p.as_vec3(),
            uv: Vec2::new(s.x as f32, s.y as f32),
        }
    }

    /// The bundle of pixel (px, py): rays, centre surface, all four corner hits.
    fn bundle(&self, px: f64, py: f64) -> ([Ray; 5], CenterSurface, [Option<SurfaceSample>; 4]) {
        let pts = [(0.5, 0.5), (0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        let rays = pts.map(|(dx, dy)| self.ray(px + dx, py + dy));
        // The Jacobian from one triangle of the plane, as the renderer would compute it.
        let tri_uv = [Vec2::ZERO, Vec2::X, Vec2::Y];
        let tri_p =
            tri_uv.map(|t| (self.p0 + f64::from(t.x) * self.a + f64::from(t.y) * self.b).as_vec3());
        let (dpdu, dpdv) = triangle_dpdu_dpdv(tri_p, tri_uv);
        let center = CenterSurface {
            sample: self.sample(px + 0.5, py + 0.5),
            normal: self.a.cross(self.b).normalize().as_vec3(),
            dpdu,
            dpdv,
        };
        let corners = [1, 2, 3, 4].map(|k| Some(self.sample(px + pts[k].0, py + pts[k].1)));
        (rays, center, corners)
    }

    fn analytic_corners(&self, px: f64, py: f64) -> [Vec2; 4] {
        [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].map(|(dx, dy)| {
            let s = self.solve(px + dx, py + dy);
            Vec2::new(s.x as f32, s.y as f32)
        })
    }
}

const SPREAD: CameraSpread = CameraSpread { pixel_size: 0.0, pixel_angle: 0.01 };

/// Corners agree to 1e-4 of the footprint's size.
fn assert_corners(fp: &UvFootprint, want: [Vec2; 4]) {
    let size = want.iter().map(|w| (*w - fp.center).length()).fold(0.0, f32::max);
    for (k, (got, want)) in fp.corners.iter().zip(want).enumerate() {
        let err = (*got - want).length();
        assert!(err <= 1e-4 * size, "corner {k}: {got} vs {want} (size {size})");
    }
}

/// Centre, top-left (grazing, about 9 degrees), bottom-right and bottom-left pixels.
const PIXELS: [(f64, f64); 4] = [(319.0, 239.0), (2.0, 3.0), (630.0, 470.0), (10.0, 460.0)];

#[test]
fn four_corners_match_the_analytic_projection() {
    let s = Scene::oblique();
    for (px, py) in PIXELS {
        let (rays, center, corners) = s.bundle(px, py);
        let fp = from_bundle(&rays, &center, &corners, SPREAD);
        assert_eq!(fp.case, BundleCase::FourCorners);
        assert_corners(&fp, s.analytic_corners(px, py));
    }
}

#[test]
fn tangent_plane_reconstruction_matches_the_analytic_projection() {
    // On a plane the tangent plane is exact: one, zero, or a diagonal pair of good
    // corners must all reproduce the true projection.
    let s = Scene::oblique();
    for (px, py) in PIXELS {
        let (rays, center, all) = s.bundle(px, py);
        for keep in [
            [false; 4],
            [false, false, true, false],
            [true, false, true, false],
            [false, true, false, true],
        ] {
            let corners: [Option<SurfaceSample>; 4] =
                std::array::from_fn(|k| all[k].filter(|_| keep[k]));
            let fp = from_bundle(&rays, &center, &corners, SPREAD);
            assert_eq!(fp.case, BundleCase::TangentPlane, "keep {keep:?}");
            assert_corners(&fp, s.analytic_corners(px, py));
        }
    }
}

#[test]
fn three_corners_complete_a_parallelogram() {
    let s = Scene::oblique();
    let (px, py) = PIXELS[0];
    let (rays, center, all) = s.bundle(px, py);
    let c = s.analytic_corners(px, py);
    for miss in 0..4 {
        let mut corners = all;
        corners[miss] = None;
        let fp = from_bundle(&rays, &center, &corners, SPREAD);
        assert_eq!(fp.case, BundleCase::ThreeCorners);
        let mut want = c;
        want[miss] = c[(miss + 3) % 4] + c[(miss + 1) % 4] - c[(miss + 2) % 4];
        assert_corners(&fp, want);
        // Perspective makes the true pixel a general quad, so the completed corner is
        // close to, not equal to, the true one.
        assert!((fp.corners[miss] - c[miss]).length() < 0.05 * (c[miss] - fp.center).length());
    }
}

#[test]
fn two_neighbouring_corners_are_mirrored_through_the_centre() {
    let s = Scene::oblique();
    let (px, py) = PIXELS[1];
    let (rays, center, all) = s.bundle(px, py);
    let c = s.analytic_corners(px, py);
    for k in 0..4 {
        let corners: [Option<SurfaceSample>; 4] =
            std::array::from_fn(|i| all[i].filter(|_| i == k || i == (k + 1) % 4));
        let fp = from_bundle(&rays, &center, &corners, SPREAD);
        assert_eq!(fp.case, BundleCase::TwoCorners);
        let mut want = c;
        want[(k + 2) % 4] = 2.0 * fp.center - c[k];
        want[(k + 3) % 4] = 2.0 * fp.center - c[(k + 1) % 4];
        assert_corners(&fp, want);
    }
}

#[test]
fn uv_seams_and_other_geometry_are_rejected() {
    let s = Scene::oblique();
    let (px, py) = PIXELS[0];
    let (rays, center, all) = s.bundle(px, py);
    let c = s.analytic_corners(px, py);
    // Corner 2 lands on another chart (UV jumps by half the texture): not used.
    let mut seam = all;
    if let Some(x) = seam[2].as_mut() {
        x.uv += Vec2::new(0.5, 0.0);
    }
    let fp = from_bundle(&rays, &center, &seam, SPREAD);
    assert_eq!(fp.case, BundleCase::ThreeCorners);
    assert_corners(&fp, [c[0], c[1], c[1] + c[3] - c[0], c[3]]);
    // Corners 1 and 3 hit another mesh: only the diagonal 0/2 is left.
    let mut other = all;
    for k in [1, 3] {
        if let Some(x) = other[k].as_mut() {
            x.geom_id = 8;
        }
    }
    let fp = from_bundle(&rays, &center, &other, SPREAD);
    assert_eq!(fp.case, BundleCase::TangentPlane);
    assert_corners(&fp, c);
}

/// A plane z = 0 with UV = (x, y) / 2, and rays through the origin region.
fn flat_center(p: Vec3, dpdu: Vec3, dpdv: Vec3) -> CenterSurface {
    CenterSurface {
        sample: SurfaceSample {
            geom_id: 1,
            prim_id: 0,
            position: p,
            uv: Vec2::new(p.x, p.y) * 0.5,
        },
        normal: Vec3::Z,
        dpdu,
        dpdv,
    }
}

#[test]
fn plane_parallel_to_the_rays_uses_the_camera_spread() {
    // The centre ray runs inside the plane z = 0 along +x; corner rays diverge by
    // +-delta in y (raster x) and z (raster y, downwards).
    let d = 0.01f32;
    let dir = |sx: f32, sy: f32| Vec3::new(1.0, sx * d, -sy * d);
    let rays = [dir(0.0, 0.0), dir(-1.0, -1.0), dir(1.0, -1.0), dir(1.0, 1.0), dir(-1.0, 1.0)]
        .map(|v| Ray::new(Vec3::ZERO, v));
    let p = Vec3::new(10.0, 0.0, 0.0);
    let center = flat_center(p, Vec3::X * 2.0, Vec3::Y * 2.0);
    let spread = CameraSpread { pixel_size: 0.0, pixel_angle: 0.02 };
    let fp = from_bundle(&rays, &center, &[None; 4], spread);
    assert_eq!(fp.case, BundleCase::CameraApprox);
    // Half-extent 0.5 * 10 * 0.02 = 0.1 world units along the raster axes (+y, -z);
    // projected on the plane only the y part stays, and UV = world / 2.
    let c = fp.center;
    let want = [-1.0f32, 1.0, 1.0, -1.0].map(|sx| c + Vec2::new(0.0, sx * 0.05));
    assert_corners(&UvFootprint { corners: fp.corners, ..fp }, want);
}

#[test]
fn corner_rays_leaving_the_plane_use_the_camera_spread_and_grazing_is_clamped() {
    // Centre ray from height 1 descending at slope 0.1 hits z = 0 at x = 10.
    let o = Vec3::new(0.0, 0.0, 1.0);
    let dir = |dy: f32, dz: f32| Vec3::new(1.0, dy, -0.1 + dz);
    let rays =
        [dir(0.0, 0.0), dir(-0.01, 0.2), dir(0.01, 0.2), dir(0.01, -0.01), dir(-0.01, -0.01)]
            .map(|v| Ray::new(o, v));
    let center = flat_center(Vec3::new(10.0, 0.0, 0.0), Vec3::X * 2.0, Vec3::Y * 2.0);
    let fp = from_bundle(&rays, &center, &[None; 4], SPREAD);
    // Corners 0 and 1 point upwards, away from the plane.
    assert_eq!(fp.case, BundleCase::CameraApprox);
    assert!(fp.corners.iter().all(|c| c.is_finite()));
    // Corners 2 and 3 meet the plane at x = 1 / 0.11: exact intersection.
    for (k, sy) in [(2usize, 0.01f32), (3, -0.01)] {
        let t = 1.0 / 0.11;
        let want = Vec2::new(t, sy * t) * 0.5;
        assert!((fp.corners[k] - want).length() < 1e-5, "{} vs {want}", fp.corners[k]);
    }
    // Grazing: the centre meets the plane at cos ~ 0.005 (200 units away), corner 0 at
    // cos ~ 1e-4 (1e4 units away). Each corner is kept within (m / GRAZING_COS) of the
    // centre, m being its ray's distance from the centre hit across the ray (about 1 for
    // corners 0 and 1, which diverge by 0.001 in y and 0.005 in z at distance 200).
    let dir = |dy: f32, dz: f32| Vec3::new(1.0, dy, -0.005 + dz);
    let rays = [
        dir(0.0, 0.0),
        dir(-0.001, 0.0049),
        dir(0.001, 0.0049),
        dir(0.001, -0.001),
        dir(-0.001, -0.001),
    ]
    .map(|v| Ray::new(o, v));
    let center = flat_center(Vec3::new(200.0, 0.0, 0.0), Vec3::X * 2.0, Vec3::Y * 2.0);
    let fp = from_bundle(&rays, &center, &[None; 4], SPREAD);
    assert_eq!(fp.case, BundleCase::TangentPlane);
    for (k, c) in fp.corners.iter().enumerate() {
        let d = rays[k + 1].dir.normalize();
        let across = (o + d * 200.0 - center.sample.position).length();
        let limit = 0.5 * across / GRAZING_COS as f32; // UV = world / 2
        let off = (*c - fp.center).length();
        assert!(off <= limit * 1.0001 && off > 0.0, "corner {k}: {off} vs limit {limit}");
    }
    // Corner 0 would be 1e4 away unclamped: it sits on the limit, pointing along +x.
    let off0 = fp.corners[0] - fp.center;
    assert!(off0.x > 0.0 && off0.x.abs() > 20.0 * off0.y.abs(), "{off0}");
}

#[test]
fn degenerate_uv_mappings_stay_finite() {
    let s = Scene::oblique();
    let (rays, mut center, all) = s.bundle(319.0, 239.0);
    center.dpdu = Vec3::ZERO;
    center.dpdv = Vec3::ZERO;
    // Measured corners are used as they are (nothing to predict them with)...
    let fp = from_bundle(&rays, &center, &all, SPREAD);
    assert_eq!(fp.case, BundleCase::FourCorners);
    assert_corners(&fp, s.analytic_corners(319.0, 239.0));
    // ...and with none, the footprint collapses to the centre.
    let fp = from_bundle(&rays, &center, &[None; 4], SPREAD);
    assert_eq!(fp.corners, [fp.center; 4]);
    // Parallel dp/du and dp/dv, and a zero normal.
    center.dpdu = Vec3::X;
    center.dpdv = Vec3::X * 2.0;
    center.normal = Vec3::ZERO;
    let fp = from_bundle(&rays, &center, &[None; 4], SPREAD);
    assert!(fp.corners.iter().all(|c| c.is_finite()));
}

#[test]
fn texture_transform_applies_to_the_footprint() {
    let s = Scene::oblique();
    let (rays, center, all) = s.bundle(319.0, 239.0);
    let fp = from_bundle(&rays, &center, &all, SPREAD);
    // Expected values from KHR_texture_transform's definition, not from UvTransform:
    // scale first, then rotate counter-clockwise as the texture is displayed (u right,
    // v down, so a quarter turn takes +u to -v and +v to +u), then offset.
    let offset = Vec2::new(0.3, -0.2);
    let expect = |p: Vec2| {
        let scaled = Vec2::new(2.0 * p.x, 3.0 * p.y);
        Vec2::new(scaled.y, -scaled.x) + offset
    };
    let t = UvTransform::from_offset_rotation_scale(offset, FRAC_PI_2, Vec2::new(2.0, 3.0));
    let ft = fp.transformed(&t);
    let close = |a: Vec2, b: Vec2| (a - b).length() <= 1e-5 * (1.0 + b.length());
    assert!(close(ft.center, expect(fp.center)), "{} vs {}", ft.center, expect(fp.center));
    for (c, d) in ft.corners.iter().zip(&fp.corners) {
        assert!(close(*c, expect(*d)), "{c} vs {}", expect(*d));
    }
    // Any rotation keeps areas; the scale multiplies them by 2 x 3.
    let t = UvTransform::from_offset_rotation_scale(offset, 0.7, Vec2::new(2.0, 3.0));
    let ft = fp.transformed(&t);
    assert!((ft.area() - 6.0 * fp.area()).abs() < 1e-4 * ft.area());
}

fn special_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -10.0f32..10.0,
        1 => Just(0.0f32),
        1 => Just(1e-30f32),
        1 => Just(1e30f32),
        1 => Just(-1e30f32),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
    ]
}

fn vec3() -> impl Strategy<Value = Vec3> {
    prop::array::uniform3(special_f32()).prop_map(Vec3::from)
}

fn vec2() -> impl Strategy<Value = Vec2> {
    prop::array::uniform2(special_f32()).prop_map(Vec2::from)
}

fn sample() -> impl Strategy<Value = SurfaceSample> {
    (0u32..2, vec3(), vec2()).prop_map(|(g, p, uv)| SurfaceSample {
        geom_id: g,
        prim_id: 0,
        position: p,
        uv,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn random_and_degenerate_bundles_never_give_nan_or_infinity(
        org in prop::array::uniform5(vec3()),
        dir in prop::array::uniform5(vec3()),
        c in sample(),
        normal in vec3(), dpdu in vec3(), dpdv in vec3(),
        corners in prop::array::uniform4(prop::option::of(sample())),
        size in special_f32(), angle in special_f32(),
    ) {
        let rays: [Ray; 5] = std::array::from_fn(|k| Ray::new(org[k], dir[k]));
        let center = CenterSurface { sample: c, normal, dpdu, dpdv };
        let spread = CameraSpread { pixel_size: size, pixel_angle: angle };
        let fp = from_bundle(&rays, &center, &corners, spread);
        prop_assert!(fp.center.is_finite(), "{fp:?}");
        prop_assert!(fp.corners.iter().all(|k| k.is_finite()), "{fp:?}");
        prop_assert!(fp.area().is_finite(), "{fp:?}");
    }
}

/// A unit sphere with the usual longitude/latitude UVs (u = phi / 2pi, v = theta / pi),
/// seen from +x so that the u = 0 / 1 seam runs down the middle of the image.
mod sphere {
    use super::*;
    use std::f64::consts::{PI, TAU};

    pub struct View {
        eye: DVec3,
        fwd: DVec3,
        right: DVec3,
        up: DVec3,
        size: f64,
        tan: f64,
    }

    impl View {
        pub fn new() -> Self {
            let eye = DVec3::new(4.0, 0.013, 0.5);
            let fwd = (-eye).normalize();
            let right = fwd.cross(DVec3::Z).normalize();
            let up = right.cross(fwd);
            Self { eye, fwd, right, up, size: 200.0, tan: (15f64).to_radians().tan() }
        }

        fn dir(&self, x: f64, y: f64) -> DVec3 {
            let sx = (2.0 * x / self.size - 1.0) * self.tan;
            let sy = (1.0 - 2.0 * y / self.size) * self.tan;
            self.fwd + sx * self.right + sy * self.up
        }

        fn hit(&self, x: f64, y: f64) -> Option<DVec3> {
            let d = self.dir(x, y);
            let (b, c) = (self.eye.dot(d), self.eye.length_squared() - 1.0);
            let disc = b * b - d.length_squared() * c;
            (disc >= 0.0).then(|| self.eye + d * ((-b - disc.sqrt()) / d.length_squared()))
        }

        fn uv(p: DVec3) -> DVec2 {
            DVec2::new(p.y.atan2(p.x).rem_euclid(TAU) / TAU, p.z.clamp(-1.0, 1.0).acos() / PI)
        }

        fn sample(p: DVec3) -> SurfaceSample {
            SurfaceSample {
                geom_id: 0,
                prim_id: 0,
                position: p.as_vec3(),
                uv: Self::uv(p).as_vec2(),
            }
        }

        /// The footprint of pixel (px, py), or `None` if the centre misses.
        pub fn footprint(&self, px: f64, py: f64) -> Option<(UvFootprint, [Option<DVec2>; 4])> {
            let pts = [(0.5, 0.5), (0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
            let rays = pts
                .map(|(dx, dy)| Ray::new(self.eye.as_vec3(), self.dir(px + dx, py + dy).as_vec3()));
            let p = self.hit(px + 0.5, py + 0.5)?;
            let (phi, theta) = (p.y.atan2(p.x), p.z.clamp(-1.0, 1.0).acos());
            // Analytic dp/du, dp/dv of the parametrisation.
            let dpdu = TAU * DVec3::new(-theta.sin() * phi.sin(), theta.sin() * phi.cos(), 0.0);
            let dpdv =
                PI * DVec3::new(theta.cos() * phi.cos(), theta.cos() * phi.sin(), -theta.sin());
            let center = CenterSurface {
                sample: Self::sample(p),
                normal: p.normalize().as_vec3(),
                dpdu: dpdu.as_vec3(),
                dpdv: dpdv.as_vec3(),
            };
            let hits = [1, 2, 3, 4].map(|k| self.hit(px + pts[k].0, py + pts[k].1));
            let corners = hits.map(|h| h.map(Self::sample));
            let fp = from_bundle(&rays, &center, &corners, SPREAD);
            Some((fp, hits.map(|h| h.map(Self::uv))))
        }
    }
}

use glam::DVec2;

#[test]
fn curved_surfaces_keep_their_corners_and_the_uv_seam_is_rejected() {
    let view = sphere::View::new();
    let (mut four, mut seam_pixels) = (0, 0);
    for py in (20..180).step_by(7) {
        for px in 20..180 {
            let Some((fp, uvs)) = view.footprint(f64::from(px), f64::from(py)) else { continue };
            let Some(uvs) = uvs.into_iter().collect::<Option<Vec<_>>>() else { continue };
            let c = fp.center.as_dvec2();
            if c.y < 0.25 || c.y > 0.75 {
                continue; // stay away from the poles, where u is singular
            }
            let straddles = uvs.iter().any(|u| (u.x - c.x).abs() > 0.5);
            let size = fp.corners.iter().map(|k| (*k - fp.center).length()).fold(0.0, f32::max);
            if straddles {
                seam_pixels += 1;
                assert_ne!(fp.case, BundleCase::FourCorners, "pixel ({px}, {py}) spans the seam");
                assert!(size < 0.05, "seam footprint exploded at ({px}, {py}): {fp:?}");
            } else {
                four += 1;
                assert_eq!(fp.case, BundleCase::FourCorners, "pixel ({px}, {py}): {fp:?}");
            }
        }
    }
    assert!(seam_pixels >= 5 && four > 500, "{seam_pixels} seam pixels, {four} others");
}

//! Footprints from random bundles are always finite (`footprint::from_bundle`'s
//! promise), whatever the corners do: miss, hit other geometry, disagree in UV, sit
//! on a degenerate UV mapping or at grazing angles.
//!
//! Half of the inputs are geometric: a plane with a random (possibly degenerate) UV
//! mapping seen by a random camera, so corners are consistent unless the input drops
//! or perturbs them. The other half are raw finite floats, including 0, subnormals and
//! values near `f32::MAX`.

use super::input::Reader;
use glam::{Vec2, Vec3};
use satrender::footprint::{from_bundle, BundleCase, CameraSpread, CenterSurface, SurfaceSample};
use satrender::ray::Ray;

fn vec3(r: &mut Reader) -> Vec3 {
    Vec3::new(r.finite_f32(), r.finite_f32(), r.finite_f32())
}

fn vec3_in(r: &mut Reader, lo: f32, hi: f32) -> Vec3 {
    Vec3::new(r.in_range(lo, hi), r.in_range(lo, hi), r.in_range(lo, hi))
}

/// A bundle from a plane and a camera.
fn geometric(
    r: &mut Reader,
) -> ([Ray; 5], CenterSurface, [Option<SurfaceSample>; 4], CameraSpread) {
    let org = vec3_in(r, -10.0, 10.0);
    let dir = vec3_in(r, -1.0, 1.0);
    let t = r.in_range(0.0, 100.0);
    let p = org + dir * t;
    let normal = vec3_in(r, -1.0, 1.0).normalize_or(Vec3::Z);
    // dP/du and dP/dv in the plane, either independent, parallel or zero.
    let a = normal.any_orthonormal_vector();
    let b = normal.cross(a);
    let (dpdu, dpdv) = match r.u8() % 4 {
        0 => (a * r.in_range(-10.0, 10.0), b * r.in_range(-10.0, 10.0)),
        1 => (a * r.in_range(-10.0, 10.0), a * r.in_range(-10.0, 10.0)),
        2 => (Vec3::ZERO, Vec3::ZERO),
        _ => (a * r.in_range(-1e-6, 1e-6), b * r.in_range(-1e6, 1e6)),
    };
    let uv0 = Vec2::new(r.in_range(-100.0, 100.0), r.in_range(-100.0, 100.0));
    let center = SurfaceSample { geom_id: 0, prim_id: 0, position: p, uv: uv0 };
    let spread =
        CameraSpread { pixel_size: r.in_range(0.0, 1.0), pixel_angle: r.in_range(0.0, 0.1) };
    let mut rays = [Ray::new(org, dir); 5];
    let mut corners = [None; 4];
    let step = r.in_range(0.0, 0.1);
    for (k, offset) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].into_iter().enumerate()
    {
        let d = dir + (a * offset.0 + b * offset.1) * step;
        rays[k + 1] = Ray::new(org, d);
        let denom = d.dot(normal);
        let tc = (p - org).dot(normal) / denom;
        if r.u8().is_multiple_of(4) || !tc.is_finite() || tc <= 0.0 {
            continue; // a miss
        }
        let q = org + d * tc;
        // UV from the plane mapping where it is invertible, else the centre's.
        let e = q - p;
        let m = glam::Mat2::from_cols(
            Vec2::new(dpdu.dot(dpdu), dpdu.dot(dpdv)),
            Vec2::new(dpdu.dot(dpdv), dpdv.dot(dpdv)),
        );
        let duv = if m.determinant().abs() > 1e-12 {
            m.inverse() * Vec2::new(e.dot(dpdu), e.dot(dpdv))
        } else {
            Vec2::ZERO
        };
        let mut uv = uv0 + duv;
        if r.u8().is_multiple_of(8) {
            uv += Vec2::new(r.in_range(-50.0, 50.0), r.in_range(-50.0, 50.0)); // a UV seam
        }
        let geom_id = if r.u8().is_multiple_of(8) { 1 } else { 0 };
        corners[k] = Some(SurfaceSample { geom_id, prim_id: 0, position: q, uv });
    }
    let surface = CenterSurface { sample: center, normal, dpdu, dpdv };
    (rays, surface, corners, spread)
}

/// A bundle of raw finite floats.
fn raw(r: &mut Reader) -> ([Ray; 5], CenterSurface, [Option<SurfaceSample>; 4], CameraSpread) {
    let rays = [(); 5].map(|_| Ray::new(vec3(r), vec3(r)));
    let sample = |r: &mut Reader| SurfaceSample {
        geom_id: r.below(2),
        prim_id: r.below(2),
        position: vec3(r),
        uv: Vec2::new(r.finite_f32(), r.finite_f32()),
    };
    let center = CenterSurface { sample: sample(r), normal: vec3(r), dpdu: vec3(r), dpdv: vec3(r) };
    let corners = [(); 4].map(|_| if r.bool() { Some(sample(r)) } else { None });
    let spread = CameraSpread { pixel_size: r.finite_f32(), pixel_angle: r.finite_f32() };
    (rays, center, corners, spread)
}

/// Builds one bundle from `data` and checks its footprint.
pub fn check(data: &[u8]) {
    let mut r = Reader::new(data);
    let (rays, center, corners, spread) = if r.bool() { geometric(&mut r) } else { raw(&mut r) };
    let fp = from_bundle(&rays, &center, &corners, spread);
    let finite = fp.center.is_finite() && fp.corners.iter().all(|c| c.is_finite());
    assert!(
        finite,
        "non-finite footprint {fp:?}\nfrom rays {rays:?}\ncenter {center:?}\ncorners {corners:?}\nspread {spread:?}"
    );
    if corners.iter().all(Option::is_none) {
        assert!(
            matches!(fp.case, BundleCase::TangentPlane | BundleCase::CameraApprox),
            "no corner hit, yet case {:?}",
            fp.case
        );
    }
}

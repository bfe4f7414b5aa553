//! Summed-area-table box filtering against a brute-force sum.
//!
//! A random small texture (1-16 texels a side, 1-4 channels, 8-bit linear), random
//! wrap modes per axis and a random axis-aligned footprint. For an axis-aligned
//! rectangle the SAT filter's box is the rectangle itself (DESIGN.md: the footprint's
//! bounding box, shrunk to its area: equal here), so the filtered value must equal
//! the exact average of the piecewise-constant texture over it, with REPEAT,
//! MIRRORED_REPEAT and CLAMP_TO_EDGE applied per axis. Boxes of at least two texels a
//! side keep clear of the magnification (bilinear) regime. Hostile footprints (raw
//! floats, NaN, huge) must not panic, and finite ones must give a finite average
//! within the texel range.

use super::input::Reader;
use glam::{Vec2, Vec4};
use satrender::footprint::{BundleCase, UvFootprint};
use satrender::texture::{
    ColorSpace, FilterKind, PreparedTexture, Sampler, TexelImage, Texels, Texture, WrapMode,
};
use std::sync::Arc;

/// Allowed difference from the brute-force average (values are in [0, 1]).
pub const TOLERANCE: f64 = 1e-4;

fn wrap(r: &mut Reader) -> WrapMode {
    match r.u8() % 3 {
        0 => WrapMode::Repeat,
        1 => WrapMode::MirroredRepeat,
        _ => WrapMode::ClampToEdge,
    }
}

/// The texel index that integer cell `i` (any integer) reads under `mode`.
pub fn wrap_index(i: i64, n: i64, mode: WrapMode) -> usize {
    let k = match mode {
        WrapMode::Repeat => i.rem_euclid(n),
        WrapMode::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n {
                m
            } else {
                2 * n - 1 - m
            }
        }
        WrapMode::ClampToEdge => i.clamp(0, n - 1),
    };
    k as usize
}

/// Exact average of the texture over `[x0, x1] x [y0, y1]` in texel units: every
/// integer cell the box touches, weighted by its overlap.
pub fn brute_average(
    img: &TexelImage,
    data: &[u8],
    s: Sampler,
    lo: [f64; 2],
    hi: [f64; 2],
) -> Vec<f64> {
    let (w, h, c) = (img.width as i64, img.height as i64, img.channels as usize);
    let mut sum = vec![0.0f64; c];
    let (ix0, ix1) = (lo[0].floor() as i64, hi[0].ceil() as i64);
    let (iy0, iy1) = (lo[1].floor() as i64, hi[1].ceil() as i64);
    for iy in iy0..iy1 {
        let wy = (hi[1].min(iy as f64 + 1.0) - lo[1].max(iy as f64)).max(0.0);
        let ty = wrap_index(iy, h, s.wrap_t);
        for ix in ix0..ix1 {
            let wx = (hi[0].min(ix as f64 + 1.0) - lo[0].max(ix as f64)).max(0.0);
            let tx = wrap_index(ix, w, s.wrap_s);
            let base = (ty * w as usize + tx) * c;
            for (k, acc) in sum.iter_mut().enumerate() {
                *acc += wx * wy * data[base + k] as f64 / 255.0;
            }
        }
    }
    let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    sum.iter().map(|v| v / area).collect()
}

/// Channels expanded to RGBA as `PreparedTexture::sample` documents.
pub fn expand(ch: &[f64]) -> [f64; 4] {
    match ch.len() {
        1 => [ch[0], ch[0], ch[0], 1.0],
        2 => [ch[0], ch[0], ch[0], ch[1]],
        3 => [ch[0], ch[1], ch[2], 1.0],
        _ => [ch[0], ch[1], ch[2], ch[3]],
    }
}

/// Runs one query drawn from `data`.
pub fn check(data: &[u8]) {
    let mut r = Reader::new(data);
    let w = 1 + r.below(16);
    let h = 1 + r.below(16);
    let channels = 1 + r.below(4) as u8;
    let texels: Vec<u8> = (0..w * h * channels as u32).map(|_| r.u8()).collect();
    let sampler = Sampler { wrap_s: wrap(&mut r), wrap_t: wrap(&mut r), ..Sampler::default() };
    let image = TexelImage { width: w, height: h, channels, texels: Texels::U8(texels.clone()) };
    let texture = Texture {
        name: "fuzz".into(),
        image: image.clone(),
        sampler,
        source_color_space: ColorSpace::Linear,
    };
    let prepared = PreparedTexture::new(Arc::new(texture), FilterKind::Sat);
    let (wf, hf) = (w as f64, h as f64);

    if r.u8() % 4 == 0 {
        // Hostile footprint: any floats. No panic; finite in, finite and in range out.
        let center = Vec2::new(r.any_f32(), r.any_f32());
        let corners = [(); 4].map(|_| Vec2::new(r.any_f32(), r.any_f32()));
        let fp = UvFootprint { center, corners, case: BundleCase::FourCorners };
        let v = prepared.sample(&fp);
        let finite_in = center.is_finite() && corners.iter().all(|c| c.is_finite());
        if finite_in {
            assert!(v.is_finite(), "non-finite result {v} for finite footprint {fp:?}");
            let ok = v.cmpge(Vec4::splat(-1e-3)).all() && v.cmple(Vec4::splat(1.0 + 1e-3)).all();
            assert!(ok, "average {v} outside the texel range for {fp:?} (sampler {sampler:?})");
        }
        return;
    }

    // An axis-aligned box: centre anywhere within a few periods, 2..48 texels a side.
    let cx = r.in_range(-4.0, 4.0) as f64 * wf;
    let cy = r.in_range(-4.0, 4.0) as f64 * hf;
    let hx = r.in_range(1.0, 24.0) as f64;
    let hy = r.in_range(1.0, 24.0) as f64;
    let uv = |x: f64, y: f64| Vec2::new((x / wf) as f32, (y / hf) as f32);
    let fp = UvFootprint {
        center: uv(cx, cy),
        corners: [
            uv(cx - hx, cy - hy),
            uv(cx + hx, cy - hy),
            uv(cx + hx, cy + hy),
            uv(cx - hx, cy + hy),
        ],
        case: BundleCase::FourCorners,
    };
    // The box the footprint really describes after rounding UVs to f32.
    let lo = [fp.corners[0].x as f64 * wf, fp.corners[0].y as f64 * hf];
    let hi = [fp.corners[2].x as f64 * wf, fp.corners[2].y as f64 * hf];
    let expected = expand(&brute_average(&image, &texels, sampler, lo, hi));
    let got = prepared.sample(&fp);
    let got = [got.x as f64, got.y as f64, got.z as f64, got.w as f64];
    for k in 0..4 {
        assert!(
            (got[k] - expected[k]).abs() <= TOLERANCE,
            "channel {k}: SAT {} vs brute force {} over texel box {lo:?}..{hi:?} of a {w}x{h}x{channels} \
             texture, {sampler:?}",
            got[k],
            expected[k]
        );
    }
}

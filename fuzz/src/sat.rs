//! Summed-area-table box queries against a brute-force sum.
//!
//! A random small texture (1-16 texels a side, 1-4 channels, 8- or 16-bit or float),
//! random wrap modes per axis and a random box in texel space:
//!
//! - `SummedAreaTable::box_average` must equal the exact average of the
//!   piecewise-constant wrapped texture over the box, computed cell by cell in f64
//!   (REPEAT, MIRRORED_REPEAT and CLAMP_TO_EDGE per axis, any number of periods);
//! - hostile boxes (raw floats: NaN, infinities, 1e38, inverted) must not panic, and
//!   every finite answer must lie between the channel's smallest and largest texel
//!   (an average with non-negative weights cannot leave that range);
//! - `PreparedTexture::sample` with the SAT filter, given an axis-aligned rectangular
//!   footprint of at least one texel a side, must give the same exact average (the
//!   filter's box is then the rectangle itself).

use super::input::Reader;
use glam::Vec2;
use satrender::footprint::{BundleCase, UvFootprint};
use satrender::texture::sat::SummedAreaTable;
use satrender::texture::{
    ColorSpace, FilterKind, PreparedTexture, Sampler, TexelImage, Texels, Texture, WrapMode,
};
use std::sync::Arc;

/// Allowed difference from the brute-force average for integer data (values in [0, 1]).
pub const TOLERANCE: f64 = 1e-6;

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

/// The cells `[lo, hi)` overlaps with their overlap lengths; a zero-width interval is
/// the cell under `lo` with weight 1 (`box_average`'s documented convention).
fn cells(lo: f64, hi: f64) -> Vec<(i64, f64)> {
    if hi <= lo {
        return vec![(lo.floor() as i64, 1.0)];
    }
    (lo.floor() as i64..hi.ceil() as i64)
        .map(|i| (i, (hi.min(i as f64 + 1.0) - lo.max(i as f64)).max(0.0)))
        .filter(|&(_, w)| w > 0.0)
        .collect()
}

/// Normalised texel values, channels interleaved.
fn values(img: &TexelImage) -> Vec<f64> {
    match &img.texels {
        Texels::U8(d) => d.iter().map(|&v| v as f64 / 255.0).collect(),
        Texels::U16(d) => d.iter().map(|&v| v as f64 / 65535.0).collect(),
        Texels::F32(d) => d.iter().map(|&v| v as f64).collect(),
    }
}

/// Exact average of the wrapped texture over `[x0, x1) x [y0, y1)` (texel units),
/// per channel, unused channels 0.
pub fn brute_average(img: &TexelImage, s: Sampler, x: (f64, f64), y: (f64, f64)) -> [f64; 4] {
    let (w, h, c) = (img.width as i64, img.height as i64, img.channels as usize);
    let v = values(img);
    let (cx, cy) = (cells(x.0, x.1), cells(y.0, y.1));
    let mut sum = [0.0f64; 4];
    let mut total = 0.0;
    for &(iy, wy) in &cy {
        let ty = wrap_index(iy, h, s.wrap_t);
        for &(ix, wx) in &cx {
            let tx = wrap_index(ix, w, s.wrap_s);
            let base = (ty * w as usize + tx) * c;
            for k in 0..c {
                sum[k] += wx * wy * v[base + k];
            }
            total += wx * wy;
        }
    }
    sum.map(|x| x / total)
}

/// Smallest and largest value of each channel.
fn channel_ranges(img: &TexelImage) -> Vec<(f64, f64)> {
    let c = img.channels as usize;
    let v = values(img);
    (0..c)
        .map(|k| {
            let ch = v.iter().skip(k).step_by(c);
            let lo = ch.clone().fold(f64::INFINITY, |a, &b| a.min(b));
            let hi = ch.fold(f64::NEG_INFINITY, |a, &b| a.max(b));
            (lo, hi)
        })
        .collect()
}

fn image(r: &mut Reader) -> TexelImage {
    let width = 1 + r.below(16);
    let height = 1 + r.below(16);
    let channels = 1 + r.below(4) as u8;
    let n = (width * height * channels as u32) as usize;
    let texels = match r.u8() % 3 {
        0 => Texels::U8((0..n).map(|_| r.u8()).collect()),
        1 => Texels::U16((0..n).map(|_| r.u32() as u16).collect()),
        _ => Texels::F32((0..n).map(|_| r.in_range(0.0, 1.0)).collect()),
    };
    TexelImage { width, height, channels, texels }
}

/// Runs one query drawn from `data`.
pub fn check(data: &[u8]) {
    let mut r = Reader::new(data);
    let img = image(&mut r);
    let sampler = Sampler { wrap_s: wrap(&mut r), wrap_t: wrap(&mut r), ..Sampler::default() };
    let (wf, hf) = (img.width as f64, img.height as f64);
    let sat = SummedAreaTable::new(&img);
    let c = img.channels as usize;
    let what = |b: &dyn std::fmt::Debug| {
        format!(
            "box {b:?} on a {}x{}x{} {:?} texture, {sampler:?}",
            img.width, img.height, c, img.texels
        )
    };

    match r.u8() % 8 {
        0 | 1 => {
            // Hostile box: any floats.
            let b = [r.any_f32(), r.any_f32(), r.any_f32(), r.any_f32()].map(f64::from);
            let got = sat.box_average(b[0], b[1], b[2], b[3], sampler.wrap_s, sampler.wrap_t);
            if b.iter().all(|v| v.is_finite()) {
                for (k, &(lo, hi)) in channel_ranges(&img).iter().enumerate() {
                    let ok = got[k].is_finite() && got[k] >= lo - 1e-3 && got[k] <= hi + 1e-3;
                    assert!(ok, "channel {k}: {} outside [{lo}, {hi}] for {}", got[k], what(&b));
                }
            }
        }
        2 => {
            // The SAT filter through PreparedTexture: an axis-aligned rectangle of at
            // least one texel a side is averaged exactly.
            let (cx, cy) = (r.in_range(-4.0, 4.0) as f64 * wf, r.in_range(-4.0, 4.0) as f64 * hf);
            let (hx, hy) = (r.in_range(0.5, 12.0) as f64, r.in_range(0.5, 12.0) as f64);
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
            // The rectangle the footprint describes after rounding to f32, centred on
            // the (rounded) centre as the filter centres it.
            let lo = (fp.corners[0].x as f64 * wf, fp.corners[0].y as f64 * hf);
            let hi = (fp.corners[2].x as f64 * wf, fp.corners[2].y as f64 * hf);
            let (mx, my) = (fp.center.x as f64 * wf, fp.center.y as f64 * hf);
            let (sx, sy) = ((hi.0 - lo.0).max(1.0) / 2.0, (hi.1 - lo.1).max(1.0) / 2.0);
            let want = brute_average(&img, sampler, (mx - sx, mx + sx), (my - sy, my + sy));
            let texture = Texture {
                name: "fuzz".into(),
                image: img.clone(),
                sampler,
                source_color_space: ColorSpace::Linear,
                channels_used: satrender::texture::ChannelMask::ALL,
            };
            let got = PreparedTexture::new(Arc::new(texture), FilterKind::Sat).sample(&fp);
            let want = satrender::texture::expand(want.map(|v| v as f32), img.channels);
            let err = (got - want).abs().max_element();
            assert!(err <= 1e-4, "SAT filter {got} vs brute force {want} for {}", what(&fp));
        }
        k => {
            // A box a few texels wide anywhere within a few periods; sometimes one
            // axis spans up to 1000 periods, sometimes an axis has zero width.
            let x0 = r.in_range(-4.0, 4.0) as f64 * wf;
            let y0 = r.in_range(-4.0, 4.0) as f64 * hf;
            let (mut dx, mut dy) = (r.in_range(0.0, 24.0) as f64, r.in_range(0.0, 24.0) as f64);
            if k == 3 {
                dx = r.in_range(0.0, 1000.0) as f64 * wf;
                dy = dy.min(3.0);
            }
            if k == 4 {
                dx = 0.0;
            }
            let got = sat.box_average(x0, y0, x0 + dx, y0 + dy, sampler.wrap_s, sampler.wrap_t);
            let want = brute_average(&img, sampler, (x0, x0 + dx), (y0, y0 + dy));
            for k in 0..4 {
                assert!(
                    (got[k] - want[k]).abs() <= TOLERANCE * (1.0 + want[k].abs()),
                    "channel {k}: SAT {} vs brute force {} for {}",
                    got[k],
                    want[k],
                    what(&[x0, y0, x0 + dx, y0 + dy])
                );
            }
        }
    }
}

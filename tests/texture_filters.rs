//! Every filter swept over the same footprints (pbrt-v4 `filters_test` habit): constant
//! textures, magnification, level selection, box construction, channel expansion.

use glam::{DVec2, Vec2, Vec4};
use proptest::prelude::*;
use satrender::footprint::{BundleCase, UvFootprint};
use satrender::texture::filter::{
    bilinear, texel_box, texel_boxes, Filter, SatFilter, TexelFootprint, TrilinearFilter,
    MAX_SLICES,
};
use satrender::texture::level::TexelLevel;
use satrender::texture::mip_chain::MipChain;
use satrender::texture::sat::SummedAreaTable;
use satrender::texture::{
    ChannelMask, ColorSpace, FilterKind, PreparedTexture, Sampler, TexelImage, Texels, Texture,
    WrapMode,
};
use std::sync::Arc;

const KINDS: [FilterKind; 5] = [
    FilterKind::Nearest,
    FilterKind::Bilinear,
    FilterKind::Trilinear,
    FilterKind::Sat,
    FilterKind::Ewa,
];
const MODES: [WrapMode; 3] = [WrapMode::Repeat, WrapMode::MirroredRepeat, WrapMode::ClampToEdge];

fn texture(image: TexelImage, ws: WrapMode, wt: WrapMode) -> Arc<Texture> {
    Arc::new(Texture {
        name: "test".into(),
        image,
        sampler: Sampler { wrap_s: ws, wrap_t: wt, mag_filter: None, min_filter: None },
        source_color_space: ColorSpace::Linear,
        channels_used: ChannelMask::ALL,
    })
}

/// A footprint from a centre and two screen-space axes (parallelogram).
fn footprint(c: Vec2, dx: Vec2, dy: Vec2) -> UvFootprint {
    let h = |sx: f32, sy: f32| c + 0.5 * (sx * dx + sy * dy);
    UvFootprint {
        center: c,
        corners: [h(-1.0, -1.0), h(1.0, -1.0), h(1.0, 1.0), h(-1.0, 1.0)],
        case: BundleCase::FourCorners,
    }
}

fn checker(w: u32, h: u32) -> TexelImage {
    let d =
        (0..h).flat_map(|j| (0..w).map(move |i| if (i + j) % 2 == 0 { 255 } else { 0 })).collect();
    TexelImage { width: w, height: h, channels: 1, texels: Texels::U8(d) }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// A constant texture is returned unchanged by every filter, wrap mode and format,
    /// for point, tiny, huge, anisotropic and degenerate footprints.
    #[test]
    fn constant_texture_is_returned_by_every_filter(
        w in 1u32..12, h in 1u32..12, fmt in 0u8..3,
        cx in -3.0f32..3.0, cy in -3.0f32..3.0,
        dx in prop::array::uniform2(-4.0f32..4.0), dy in prop::array::uniform2(-4.0f32..4.0),
        scale in prop_oneof![Just(0.0f32), Just(1e-4f32), Just(0.05f32), Just(1.0f32), Just(40.0f32)],
    ) {
        let n = (w * h * 4) as usize;
        let (texels, value) = match fmt {
            0 => (Texels::U8([51, 102, 153, 204].repeat(n / 4).into()), Vec4::new(0.2, 0.4, 0.6, 0.8)),
            1 => (Texels::U16([13107, 26214, 39321, 52428].repeat(n / 4).into()), Vec4::new(0.2, 0.4, 0.6, 0.8)),
            _ => (Texels::F32([2.5, 0.0, 7.0, 1.0].repeat(n / 4).into()), Vec4::new(2.5, 0.0, 7.0, 1.0)),
        };
        let img = TexelImage { width: w, height: h, channels: 4, texels };
        let fp = footprint(
            Vec2::new(cx, cy),
            Vec2::from(dx) * scale,
            Vec2::from(dy) * scale,
        );
        for ws in MODES {
            for wt in MODES {
                let tex = texture(img.clone(), ws, wt);
                for kind in KINDS {
                    let got = PreparedTexture::new(tex.clone(), kind).sample(&fp);
                    prop_assert!(
                        (got - value).abs().max_element() < 1e-5,
                        "{kind:?} {ws:?}/{wt:?}: {got} != {value}"
                    );
                }
            }
        }
    }
}

#[test]
fn channels_expand_to_rgba() {
    let cases: [(u8, Vec<u8>, Vec4); 4] = [
        (1, vec![51], Vec4::new(0.2, 0.2, 0.2, 1.0)),
        (2, vec![51, 102], Vec4::new(0.2, 0.2, 0.2, 0.4)),
        (3, vec![51, 102, 153], Vec4::new(0.2, 0.4, 0.6, 1.0)),
        (4, vec![51, 102, 153, 204], Vec4::new(0.2, 0.4, 0.6, 0.8)),
    ];
    for (c, d, want) in cases {
        let img = TexelImage { width: 1, height: 1, channels: c, texels: Texels::U8(d.into()) };
        for kind in KINDS {
            let p = PreparedTexture::new(
                texture(img.clone(), WrapMode::Repeat, WrapMode::Repeat),
                kind,
            );
            let got = p.sample(&UvFootprint::point(Vec2::new(0.3, 0.7)));
            assert!((got - want).abs().max_element() < 1e-6, "{c} channels, {kind:?}: {got}");
        }
    }
}

#[test]
fn nearest_returns_the_texel_under_the_centre_with_top_left_origin() {
    // 2x2: texel (i, j) = 10 * (2j + i); UV (0,0) is the top-left of texel (0, 0).
    let img = TexelImage {
        width: 2,
        height: 2,
        channels: 1,
        texels: Texels::F32(vec![0.0, 10.0, 20.0, 30.0].into()),
    };
    for ws in MODES {
        let p = PreparedTexture::new(texture(img.clone(), ws, ws), FilterKind::Nearest);
        let at = |u: f32, v: f32| p.sample(&UvFootprint::point(Vec2::new(u, v))).x;
        assert_eq!(at(0.25, 0.25), 0.0);
        assert_eq!(at(0.75, 0.25), 10.0);
        assert_eq!(at(0.25, 0.75), 20.0);
        assert_eq!(at(0.99, 0.99), 30.0);
    }
    let rep = PreparedTexture::new(
        texture(img.clone(), WrapMode::Repeat, WrapMode::Repeat),
        FilterKind::Nearest,
    );
    assert_eq!(rep.sample(&UvFootprint::point(Vec2::new(-0.25, 1.25))).x, 10.0);
    let mir = PreparedTexture::new(
        texture(img.clone(), WrapMode::MirroredRepeat, WrapMode::MirroredRepeat),
        FilterKind::Nearest,
    );
    assert_eq!(mir.sample(&UvFootprint::point(Vec2::new(-0.25, 1.25))).x, 20.0);
    let cl = PreparedTexture::new(
        texture(img, WrapMode::ClampToEdge, WrapMode::ClampToEdge),
        FilterKind::Nearest,
    );
    assert_eq!(cl.sample(&UvFootprint::point(Vec2::new(-5.0, 9.0))).x, 20.0);
}

#[test]
fn bilinear_interpolates_between_texel_centres() {
    let img =
        TexelImage { width: 2, height: 1, channels: 1, texels: Texels::F32(vec![0.0, 8.0].into()) };
    let level = TexelLevel::from_image(&img);
    let c = WrapMode::ClampToEdge;
    assert_eq!(bilinear(&level, 0.5, 0.5, c, c)[0], 0.0);
    assert_eq!(bilinear(&level, 1.5, 0.5, c, c)[0], 8.0);
    assert_eq!(bilinear(&level, 1.0, 0.5, c, c)[0], 4.0);
    assert_eq!(bilinear(&level, 0.75, 0.1, c, c)[0], 2.0);
    // REPEAT blends the last texel with the first across the seam.
    let r = WrapMode::Repeat;
    assert_eq!(bilinear(&level, 0.0, 0.5, r, r)[0], 4.0);
    assert_eq!(bilinear(&level, 2.25, 0.5, r, r)[0], 2.0);
}

/// Under magnification the SAT filter's one-texel box is exactly bilinear filtering,
/// in every wrap mode, at arbitrary positions.
#[test]
fn sat_under_magnification_equals_bilinear() {
    let d: Vec<u8> = (0..5 * 3 * 3).map(|k| (k * 53 % 256) as u8).collect();
    let img = TexelImage { width: 5, height: 3, channels: 3, texels: Texels::U8(d.into()) };
    for ws in MODES {
        for wt in MODES {
            let tex = texture(img.clone(), ws, wt);
            let sat = PreparedTexture::new(tex.clone(), FilterKind::Sat);
            let bil = PreparedTexture::new(tex, FilterKind::Bilinear);
            for k in 0..200 {
                let t = k as f32 * 0.618;
                let uv = Vec2::new((t * 1.37).sin() * 2.3, (t * 0.71).cos() * 1.9);
                let fp = footprint(uv, Vec2::new(0.05, 0.01), Vec2::new(-0.02, 0.1));
                let (a, b) = (sat.sample(&fp), bil.sample(&fp));
                assert!((a - b).abs().max_element() < 1e-5, "{ws:?}/{wt:?} at {uv}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn sat_box_keeps_area_and_aspect_and_is_centred() {
    // A rotated, sheared quad in texel space.
    let fp = TexelFootprint {
        center: DVec2::new(10.0, 20.0),
        corners: [
            DVec2::new(4.0, 18.0),
            DVec2::new(15.0, 16.0),
            DVec2::new(17.0, 23.0),
            DVec2::new(5.0, 22.0),
        ],
    };
    let b = texel_box(&fp, 0.0);
    let (lo, hi) = fp.bounds();
    let bb = hi - lo;
    let size = b.size();
    assert!((size.x * size.y - fp.area()).abs() < 1e-9);
    assert!((size.x / size.y - bb.x / bb.y).abs() < 1e-9);
    assert!(((b.min + b.max) * 0.5 - fp.center).length() < 1e-12);
    // Shrinking never grows the box, and a sub-texel side is widened to one texel.
    assert!(size.x <= bb.x && size.y <= bb.y);
    let thin = TexelFootprint::point(DVec2::new(1.0, 1.0));
    assert_eq!(texel_box(&thin, 1.0).size(), DVec2::ONE);
}

#[test]
fn sat_averages_a_checkerboard_over_large_footprints() {
    let tex = texture(checker(8, 8), WrapMode::Repeat, WrapMode::Repeat);
    let sat = PreparedTexture::new(tex, FilterKind::Sat);
    // An axis-aligned 4x4-texel footprint (in UV: 0.5 x 0.5) covers 8 black, 8 white.
    let fp = footprint(Vec2::new(0.5, 0.5), Vec2::new(0.5, 0.0), Vec2::new(0.0, 0.5));
    assert!((sat.sample(&fp).x - 0.5).abs() < 1e-6);
    // Three texels wide, one tall, starting on a white texel: 2/3 white... centred on
    // texel (1, 0)'s centre: covers texels 0, 1, 2 of row 0 = white, black, white.
    let fp = footprint(
        Vec2::new(1.5 / 8.0, 0.5 / 8.0),
        Vec2::new(3.0 / 8.0, 0.0),
        Vec2::new(0.0, 1.0 / 8.0),
    );
    assert!((sat.sample(&fp).x - 2.0 / 3.0).abs() < 1e-6);
}

#[test]
fn mip_levels_follow_the_convention_and_keep_the_mean() {
    for (w, h) in [(7u32, 5u32), (16, 16), (1, 9), (6, 1)] {
        let d: Vec<f32> = (0..w * h).map(|k| ((k * 7919) % 97) as f32).collect();
        let mean = d.iter().map(|&v| f64::from(v)).sum::<f64>() / f64::from(w * h);
        let img = TexelImage { width: w, height: h, channels: 1, texels: Texels::F32(d.into()) };
        let chain = MipChain::new(&img);
        assert_eq!(chain.len() as u32, 1 + 31 - w.max(h).leading_zeros());
        for l in 0..chain.len() {
            let lv = chain.level(l);
            assert_eq!((lv.width(), lv.height()), ((w >> l).max(1), (h >> l).max(1)));
            let mut s = 0.0;
            for j in 0..lv.height() {
                for i in 0..lv.width() {
                    let c = WrapMode::ClampToEdge;
                    s += f64::from(lv.fetch(i64::from(i), i64::from(j), c, c)[0]);
                }
            }
            let m = s / f64::from(lv.width() * lv.height());
            assert!((m - mean).abs() < 1e-4 * mean.max(1.0), "{w}x{h} level {l}: {m} vs {mean}");
        }
    }
}

#[test]
fn trilinear_lod_is_log2_of_the_longer_derivative() {
    let fp = |dx: f64, dy: f64| {
        let c = DVec2::new(8.0, 8.0);
        let (a, b) = (DVec2::new(dx, 0.0), DVec2::new(0.0, dy));
        TexelFootprint {
            center: c,
            corners: [c - 0.5 * (a + b), c + 0.5 * (a - b), c + 0.5 * (a + b), c - 0.5 * (a - b)],
        }
    };
    assert!((TrilinearFilter::lod(&fp(4.0, 1.0)) - 2.0).abs() < 1e-12);
    assert!((TrilinearFilter::lod(&fp(1.0, 8.0)) - 3.0).abs() < 1e-12);
    assert_eq!(TrilinearFilter::lod(&fp(0.0, 0.0)), f64::NEG_INFINITY);
    // On a 1-texel checkerboard, level 1 (2x2 averages) is flat grey: a footprint of
    // exactly 2 texels per pixel samples it; a point samples level 0.
    let tex = texture(checker(16, 16), WrapMode::Repeat, WrapMode::Repeat);
    let tri = PreparedTexture::new(tex, FilterKind::Trilinear);
    let s = 2.0 / 16.0;
    let grey = tri.sample(&footprint(Vec2::new(0.3, 0.6), Vec2::new(s, 0.0), Vec2::new(0.0, s)));
    assert!((grey.x - 0.5).abs() < 1e-6, "{grey}");
    let texel = tri.sample(&UvFootprint::point(Vec2::new(0.5 / 16.0, 0.5 / 16.0)));
    assert!((texel.x - 1.0).abs() < 1e-6);
}

#[test]
fn ewa_averages_a_checkerboard_and_is_exact_at_a_point() {
    let tex = texture(checker(64, 64), WrapMode::Repeat, WrapMode::Repeat);
    let ewa = PreparedTexture::new(tex, FilterKind::Ewa);
    // Isotropic and strongly anisotropic (clamped to 8:1) footprints, both well above a
    // texel, see the mean.
    for (dx, dy) in
        [(Vec2::new(0.1, 0.0), Vec2::new(0.0, 0.1)), (Vec2::new(0.5, 0.2), Vec2::new(-0.004, 0.01))]
    {
        let v = ewa.sample(&footprint(Vec2::new(0.37, 0.61), dx, dy)).x;
        assert!((v - 0.5).abs() < 0.02, "{v}");
    }
    // A point footprint is bilinear at level 0: a texel centre returns the texel.
    let v = ewa.sample(&UvFootprint::point(Vec2::new(2.5 / 64.0, 0.5 / 64.0))).x;
    assert!((v - 1.0).abs() < 1e-6);
}

#[test]
fn all_filters_agree_on_the_mean_of_a_large_footprint() {
    // A smooth texture: every filter over a footprint covering whole periods returns
    // close to the mean; SAT over exactly one period returns it exactly.
    let (w, h) = (32u32, 32u32);
    let d: Vec<f32> = (0..h)
        .flat_map(|j| (0..w).map(move |i| 1.0 + (i as f32 * 0.2).sin() * (j as f32 * 0.3).cos()))
        .collect();
    let mean = d.iter().map(|&v| f64::from(v)).sum::<f64>() / f64::from(w * h);
    let img = TexelImage { width: w, height: h, channels: 1, texels: Texels::F32(d.into()) };
    let tex = texture(img, WrapMode::Repeat, WrapMode::Repeat);
    let fp = footprint(Vec2::new(0.5, 0.5), Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0));
    let sat = PreparedTexture::new(tex.clone(), FilterKind::Sat).sample(&fp).x;
    assert!((f64::from(sat) - mean).abs() < 1e-6);
    for kind in [FilterKind::Trilinear, FilterKind::Ewa] {
        let v = PreparedTexture::new(tex.clone(), kind).sample(&fp).x;
        assert!((f64::from(v) - mean).abs() < 0.05, "{kind:?}: {v} vs {mean}");
    }
}

#[test]
fn bytes_per_texel_are_reported() {
    let img = TexelImage {
        width: 64,
        height: 64,
        channels: 4,
        texels: Texels::U8(vec![7; 64 * 64 * 4].into()),
    };
    let tex = texture(img, WrapMode::Repeat, WrapMode::Repeat);
    let b = |k| PreparedTexture::new(tex.clone(), k).bytes_per_texel();
    assert!((b(FilterKind::Sat) - 16.0 * 65.0 * 65.0 / 4096.0).abs() < 1e-9);
    assert_eq!(b(FilterKind::Nearest), 16.0);
    assert_eq!(b(FilterKind::Bilinear), 16.0);
    // Full pyramid: 16 * (1 + 1/4 + 1/16 + ...) for 64x64 (7 levels).
    let pyramid: f64 =
        (0..7).map(|l| 16.0 * f64::from((64u32 >> l) * (64 >> l))).sum::<f64>() / 4096.0;
    assert!((b(FilterKind::Trilinear) - pyramid).abs() < 1e-9);
    assert!((b(FilterKind::Ewa) - pyramid).abs() < 1e-9);
}

#[test]
fn non_finite_footprints_give_finite_values() {
    let tex = texture(checker(4, 4), WrapMode::MirroredRepeat, WrapMode::ClampToEdge);
    let bad = UvFootprint {
        center: Vec2::new(f32::NAN, 0.5),
        corners: [
            Vec2::new(f32::INFINITY, 0.0),
            Vec2::new(1e30, -1e30),
            Vec2::ZERO,
            Vec2::new(0.0, f32::NAN),
        ],
        case: BundleCase::CameraApprox,
    };
    for kind in KINDS {
        let v = PreparedTexture::new(tex.clone(), kind).sample(&bad);
        assert!(v.is_finite(), "{kind:?}: {v}");
    }
}

/// A checkerboard of `square`-texel squares on a `size x size` texture.
fn coarse_checker(size: u32, square: u32) -> TexelImage {
    let d = (0..size)
        .flat_map(|j| {
            (0..size)
                .map(move |i| if (i / square + j / square).is_multiple_of(2) { 255 } else { 0 })
        })
        .collect();
    TexelImage { width: size, height: size, channels: 1, texels: Texels::U8(d) }
}

/// A parallelogram footprint in texel space from its centre and two axes.
fn texel_parallelogram(c: DVec2, dx: DVec2, dy: DVec2) -> TexelFootprint {
    let h = |a: f64, b: f64| c + 0.5 * (a * dx + b * dy);
    TexelFootprint { center: c, corners: [h(-1.0, -1.0), h(1.0, -1.0), h(1.0, 1.0), h(-1.0, 1.0)] }
}

fn sat_filter(img: &TexelImage, ws: WrapMode, wt: WrapMode, max_boxes: usize) -> SatFilter {
    SatFilter::with_max_boxes(SummedAreaTable::new(img), ws, wt, max_boxes)
}

/// The exact average of a 1-channel 8-bit REPEAT texture over a parallelogram, by
/// dense midpoint sampling of the parallelogram's own parameters.
fn brute_parallelogram_average(img: &TexelImage, fp: &TexelFootprint, n: usize) -> f64 {
    let Texels::U8(d) = &img.texels else { unreachable!("8-bit test image") };
    let (dx, dy) = fp.axes();
    let mut s = 0.0;
    for a in 0..n {
        for b in 0..n {
            let fa = (a as f64 + 0.5) / n as f64 - 0.5;
            let fb = (b as f64 + 0.5) / n as f64 - 0.5;
            let p = fp.center + fa * dx + fb * dy;
            let i = p.x.floor().rem_euclid(f64::from(img.width)) as usize;
            let j = p.y.floor().rem_euclid(f64::from(img.height)) as usize;
            s += f64::from(d[j * img.width as usize + i]) / 255.0;
        }
    }
    s / (n * n) as f64
}

fn wrap_pairs() -> impl Iterator<Item = (WrapMode, WrapMode)> {
    MODES.into_iter().flat_map(|a| MODES.into_iter().map(move |b| (a, b)))
}

fn noise(w: u32, h: u32, c: u8, seed: u32) -> TexelImage {
    let mut x = seed | 1;
    let d = (0..w * h * u32::from(c))
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            (x >> 24) as u8
        })
        .collect();
    TexelImage { width: w, height: h, channels: c, texels: Texels::U8(d) }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// An axis-aligned rectangular footprint is its own bounding box: the anisotropic
    /// filter takes exactly the single box, bit for bit, at any size and aspect, in
    /// every wrap mode.
    #[test]
    fn axis_aligned_footprints_give_exactly_the_single_box(
        w in 1u32..20, h in 1u32..20, seed in any::<u32>(),
        cx in -40.0f64..40.0, cy in -40.0f64..40.0,
        a in prop_oneof![0.01f64..1.0, 1.0f64..64.0], b in prop_oneof![0.01f64..1.0, 1.0f64..64.0],
        swap in any::<bool>(), flip in any::<bool>(),
    ) {
        let img = noise(w, h, 3, seed);
        let (mut dx, mut dy) = (DVec2::new(a, 0.0), DVec2::new(0.0, b));
        if swap { std::mem::swap(&mut dx, &mut dy); }
        if flip { dx = -dx; }
        let fp = texel_parallelogram(DVec2::new(cx, cy), dx, dy);
        let (boxes, n) = texel_boxes(&fp, 1.0, MAX_SLICES);
        prop_assert_eq!(n, 1);
        prop_assert_eq!(boxes[0], (texel_box(&fp, 1.0), 1.0));
        for (ws, wt) in wrap_pairs() {
            let aniso = sat_filter(&img, ws, wt, MAX_SLICES).filter(&fp);
            let single = sat_filter(&img, ws, wt, 1).filter(&fp);
            prop_assert_eq!(aniso, single, "{:?}/{:?}", ws, wt);
        }
    }
}

/// The single-box option (`max_boxes = 1`) is the old filter: one SAT query over
/// `texel_box`, for any footprint.
#[test]
fn single_box_option_is_one_query_over_texel_box() {
    let img = noise(13, 7, 4, 99);
    for (ws, wt) in wrap_pairs() {
        let single = sat_filter(&img, ws, wt, 1);
        let table = SummedAreaTable::new(&img);
        for k in 0..50 {
            let t = f64::from(k);
            let fp = texel_parallelogram(
                DVec2::new(t * 3.7 - 40.0, t * 1.3 - 20.0),
                DVec2::new(t.cos(), t.sin()) * (1.0 + t),
                DVec2::new(-t.sin(), t.cos()) * 0.7,
            );
            let b = texel_box(&fp, 1.0);
            let want = table.box_average(b.min.x, b.min.y, b.max.x, b.max.y, ws, wt);
            assert_eq!(single.filter(&fp), want.map(|v| v as f32), "{ws:?}/{wt:?} {k}");
        }
    }
}

#[test]
fn slice_count_follows_the_anisotropy_and_weights_sum_to_one() {
    let rot = |deg: f64| {
        let r = deg.to_radians();
        (DVec2::new(r.cos(), r.sin()), DVec2::new(-r.sin(), r.cos()))
    };
    let c = DVec2::new(5.0, 7.0);
    // (major length, minor width, expected boxes): major / max(minor, 1) rounded to
    // the nearest integer (halves down), clamped to MAX_SLICES; sub-texel footprints
    // keep one box (magnification), nearly square ones too.
    for (major, minor, want) in [
        (8.0, 2.0, 4),
        (9.0, 2.0, 4),
        (9.4, 2.0, 5),
        (2.8, 2.0, 1),
        (8.0, 0.25, 8),
        (100.0, 1.0, MAX_SLICES),
        (0.9, 0.05, 1),
        (3.0, 3.0, 1),
    ] {
        let (u, v) = rot(30.0);
        let fp = texel_parallelogram(c, u * major, v * minor);
        let (boxes, n) = texel_boxes(&fp, 1.0, MAX_SLICES);
        assert_eq!(n, want, "{major} x {minor}");
        let sum: f64 = boxes[..n].iter().map(|b| b.1).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        // The boxes' weighted centre is the footprint's centre.
        let centre: DVec2 = boxes[..n].iter().map(|(b, w)| 0.5 * (b.min + b.max) * *w).sum();
        assert!((centre - c).length() < 1e-9, "{centre}");
        assert_eq!(texel_boxes(&fp, 1.0, 1).1, 1);
    }
}

/// A long footprint at 35 degrees to the axes of a coarse checkerboard (8-texel squares)
/// covers 8 periods: its true average is the checker mean to within 0.02. The single box
/// (side about 11 texels, under one 16-texel period) swings with position; the
/// anisotropic filter stays at the mean.
#[test]
fn long_diagonal_footprint_averages_a_checker_to_its_mean() {
    let img = coarse_checker(64, 8);
    let r = WrapMode::Repeat;
    let aniso = sat_filter(&img, r, r, MAX_SLICES);
    let single = sat_filter(&img, r, r, 1);
    let ang = 35f64.to_radians();
    let (u, v) = (DVec2::new(ang.cos(), ang.sin()), DVec2::new(-ang.sin(), ang.cos()));
    let (mut worst_aniso, mut worst_single) = (0.0f64, 0.0f64);
    for k in 0..64 {
        let c = DVec2::new(f64::from(k) * 1.37 + 3.1, f64::from(k) * 0.71 + 9.4);
        let fp = texel_parallelogram(c, u * 128.0, v);
        let truth = brute_parallelogram_average(&img, &fp, 600);
        assert!((truth - 0.5).abs() < 0.02, "truth {truth}");
        worst_aniso = worst_aniso.max((f64::from(aniso.filter(&fp)[0]) - 0.5).abs());
        worst_single = worst_single.max((f64::from(single.filter(&fp)[0]) - 0.5).abs());
    }
    assert!(worst_aniso < 0.03, "anisotropic SAT off the mean by {worst_aniso}");
    assert!(worst_single > 0.05, "single box unexpectedly at the mean ({worst_single})");
}

/// Without clamping (anisotropy 16), the anisotropic filter follows the exact average
/// over the footprint, which here is far from the mean; the single box does not.
#[test]
fn diagonal_footprint_matches_the_brute_force_average() {
    let img = coarse_checker(64, 8);
    let r = WrapMode::Repeat;
    let aniso = sat_filter(&img, r, r, MAX_SLICES);
    let single = sat_filter(&img, r, r, 1);
    let ang = 37f64.to_radians();
    let (u, v) = (DVec2::new(ang.cos(), ang.sin()), DVec2::new(-ang.sin(), ang.cos()));
    let (mut worst_aniso, mut worst_single) = (0.0f64, 0.0f64);
    for k in 0..64 {
        let c = DVec2::new(f64::from(k) * 1.37 + 3.1, f64::from(k) * 0.71 + 9.4);
        let fp = texel_parallelogram(c, u * 32.0, v * 2.0);
        let truth = brute_parallelogram_average(&img, &fp, 600);
        worst_aniso = worst_aniso.max((f64::from(aniso.filter(&fp)[0]) - truth).abs());
        worst_single = worst_single.max((f64::from(single.filter(&fp)[0]) - truth).abs());
    }
    assert!(worst_aniso < 0.03, "anisotropic SAT off the exact average by {worst_aniso}");
    assert!(worst_single > 0.2, "single box unexpectedly close ({worst_single})");
}

/// Long diagonal footprints (many boxes) on a constant texture return the constant in
/// every wrap mode, including boxes that run off CLAMP_TO_EDGE images.
#[test]
fn constant_texture_stays_constant_under_anisotropic_footprints() {
    let img = TexelImage {
        width: 5,
        height: 3,
        channels: 2,
        texels: Texels::U16([13107, 52428].repeat(15).into()),
    };
    for (ws, wt) in wrap_pairs() {
        let f = sat_filter(&img, ws, wt, MAX_SLICES);
        for k in 0..40 {
            let t = f64::from(k) * 0.77;
            let (u, v) = (DVec2::new(t.cos(), t.sin()), DVec2::new(-t.sin(), t.cos()));
            let fp = texel_parallelogram(
                DVec2::new(t * 9.0 - 30.0, 17.0 - t * 5.0),
                u * (2.0 + 30.0 * t),
                v * 0.6,
            );
            if k > 0 {
                assert!(texel_boxes(&fp, 1.0, MAX_SLICES).1 > 1, "{k}: expected several boxes");
            }
            let got = f.filter(&fp);
            assert!(
                (got[0] - 0.2).abs() < 1e-6 && (got[1] - 0.8).abs() < 1e-6,
                "{ws:?}/{wt:?}: {got:?}"
            );
        }
    }
}

/// Lines, points, bow-ties, collapsed and enormous quads: finite values inside the
/// texture's range, weights summing to 1.
#[test]
fn degenerate_footprints_stay_finite() {
    let img = checker(8, 8);
    let c = DVec2::new(3.3, 4.1);
    let quads = [
        [c, c + DVec2::new(20.0, 20.0), c + DVec2::new(20.0, 20.0), c],
        [c; 4],
        [c, c + DVec2::new(10.0, 3.0), c + DVec2::new(0.0, 3.0), c + DVec2::new(10.0, 0.0)],
        [c, c + DVec2::new(1e-9, 30.0), c + DVec2::new(2e-9, 60.0), c + DVec2::new(1e-9, 30.0)],
        [
            c - DVec2::splat(1e12),
            c + DVec2::new(1e12, -3e11),
            c + DVec2::splat(1e12),
            c + DVec2::new(-1e12, 1.0),
        ],
        [
            c,
            c + DVec2::new(f64::MIN_POSITIVE, 0.0),
            c + DVec2::new(5.0, 5.0),
            c + DVec2::new(0.0, 1e-300),
        ],
    ];
    for corners in quads {
        let fp = TexelFootprint { center: c, corners };
        let (boxes, n) = texel_boxes(&fp, 1.0, MAX_SLICES);
        assert!((1..=MAX_SLICES).contains(&n));
        let sum: f64 = boxes[..n].iter().map(|b| b.1).sum();
        assert!((sum - 1.0).abs() < 1e-9, "{corners:?}: weights {sum}");
        for (ws, wt) in wrap_pairs() {
            let v = sat_filter(&img, ws, wt, MAX_SLICES).filter(&fp)[0];
            assert!(v.is_finite() && (-1e-6..=1.0 + 1e-6).contains(&v), "{corners:?}: {v}");
        }
    }
}

/// A base normal map ([`ChannelMask::NORMAL_MAP`]) of 8-bit texels from `f`.
fn normal_map(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> Arc<Texture> {
    let mut d = Vec::new();
    for y in 0..h {
        for x in 0..w {
            d.extend_from_slice(&f(x, y));
        }
    }
    let img = TexelImage { width: w, height: h, channels: 3, texels: Texels::U8(d.into()) };
    let mut t = Arc::unwrap_or_clone(texture(img, WrapMode::Repeat, WrapMode::Repeat));
    t.channels_used = ChannelMask::NORMAL_MAP;
    Arc::new(t)
}

#[test]
fn normal_maps_with_moments_give_the_mean_slope_normal_without_an_rgb_table() {
    let fp = footprint(Vec2::new(0.4, 0.6), Vec2::new(0.3, 0.05), Vec2::new(-0.02, 0.2));
    // A constant tilted map: the moments' normal is the texel's (to the 16-bit slope
    // step), at unit length, like the RGB table's average.
    let tilted = normal_map(16, 16, |_, _| [192, 100, 222]);
    let with = PreparedTexture::with_moments(tilted.clone(), FilterKind::Sat, true);
    let without = PreparedTexture::with_moments(tilted.clone(), FilterKind::Sat, false);
    let (a, b) = (with.sample(&fp), without.sample(&fp));
    let decode = |v: Vec4| v.truncate() * 2.0 - glam::Vec3::ONE;
    assert!((decode(a).normalize() - decode(b).normalize()).length() < 1e-4, "{a} vs {b}");
    assert!((decode(a).length() - 1.0).abs() < 1e-5, "{a}");
    assert_eq!(a.w, 1.0);
    // Moments instead of the RGB table: 20 bytes a texel (4 + 1 channels), not 12 + 20.
    let cells = 17.0 * 17.0 / 256.0;
    assert!((with.bytes_per_texel() - 20.0 * cells).abs() < 1e-9, "{}", with.bytes_per_texel());
    assert!((without.bytes_per_texel() - 12.0 * cells).abs() < 1e-9);
    // Other filters ignore the moments and read the RGB image.
    let nearest = PreparedTexture::with_moments(tilted, FilterKind::Nearest, true);
    assert!((nearest.sample(&fp) - b).abs().max_element() < 0.01);
    // Columns alternating between slopes +d and -d: the mean normal is +Z, shortened to
    // the length of the mean unit normal, 1 / sqrt(1 + d^2) (Toksvig sees the spread).
    let n = glam::Vec3::new(0.3, 0.0, 1.0).normalize();
    let enc = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
    let bumpy =
        normal_map(16, 4, |x, _| [if x % 2 == 0 { enc(n.x) } else { enc(-n.x) }, 128, enc(n.z)]);
    let p = PreparedTexture::new(bumpy.clone(), FilterKind::Sat);
    let whole = footprint(Vec2::splat(0.5), Vec2::X, Vec2::Y);
    let v = decode(p.sample(&whole));
    let d = f64::from(n.x / n.z);
    let expected = (1.0 / (1.0 + d * d)).sqrt() as f32;
    // (G = 128 decodes to a slope of -1/255, not 0.)
    assert!(v.x.abs() < 1e-3 && (v.y - 1.0 / 255.0).abs() < 1e-3, "{v}");
    assert!((v.length() - expected).abs() < 5e-3, "{v}: {} vs {expected}", v.length());
    // The cached lookup (shared with the LEAN statistics) gives the same value.
    let mut cache = satrender::texture::filter::LookupCache::default();
    let st = p.slope_stats_cached(&whole, &mut cache).expect("moments");
    assert_eq!(p.sample_cached(&whole, &mut cache), p.sample(&whole));
    assert!((st.mean.x).abs() < 1e-3, "{st:?}");
}

#[test]
fn a_normal_map_also_read_as_colour_keeps_its_rgb_table() {
    let mut t = Arc::unwrap_or_clone(normal_map(8, 8, |x, _| [(x * 30) as u8, 128, 250]));
    t.channels_used = ChannelMask::NORMAL_MAP.union(ChannelMask::RGB);
    let t = Arc::new(t);
    let fp = footprint(Vec2::new(0.3, 0.3), Vec2::new(0.2, 0.0), Vec2::new(0.0, 0.2));
    let with = PreparedTexture::with_moments(t.clone(), FilterKind::Sat, true);
    let without = PreparedTexture::with_moments(t, FilterKind::Sat, false);
    assert_eq!(with.sample(&fp), without.sample(&fp));
    assert!(with.bytes_per_texel() > without.bytes_per_texel());
}

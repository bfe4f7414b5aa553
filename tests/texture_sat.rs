//! Summed-area table box averages against a brute-force f64 integration of the
//! wrapped piecewise-constant texture.

use proptest::prelude::*;
use satrender::texture::sat::{SatStorage, SummedAreaTable};
use satrender::texture::wrap::wrap_index;
use satrender::texture::{TexelImage, Texels, WrapMode};

const MODES: [WrapMode; 3] = [WrapMode::Repeat, WrapMode::MirroredRepeat, WrapMode::ClampToEdge];

/// Normalised texel value, as the table defines it.
fn texel(img: &TexelImage, i: u32, j: u32, c: usize) -> f64 {
    let k = (j as usize * img.width as usize + i as usize) * img.channels as usize + c;
    match &img.texels {
        Texels::U8(d) => f64::from(d[k]) / 255.0,
        Texels::U16(d) => f64::from(d[k]) / 65535.0,
        Texels::F32(d) => f64::from(d[k]),
    }
}

/// Integrates texel by texel over every cell the box touches.
fn brute_average(img: &TexelImage, b: [f64; 4], ws: WrapMode, wt: WrapMode) -> [f64; 4] {
    let [x0, y0, x1, y1] = b;
    let mut sum = [0.0; 4];
    for j in y0.floor() as i64..y1.ceil() as i64 {
        let hy = (y1.min(j as f64 + 1.0) - y0.max(j as f64)).max(0.0);
        for i in x0.floor() as i64..x1.ceil() as i64 {
            let hx = (x1.min(i as f64 + 1.0) - x0.max(i as f64)).max(0.0);
            let (ti, tj) = (wrap_index(i, img.width, ws), wrap_index(j, img.height, wt));
            for (c, s) in sum.iter_mut().enumerate().take(img.channels as usize) {
                *s += hx * hy * texel(img, ti, tj, c);
            }
        }
    }
    let area = (x1 - x0) * (y1 - y0);
    sum.map(|s| s / area)
}

fn image_strategy() -> impl Strategy<Value = TexelImage> {
    let dims = prop_oneof![
        Just((1u32, 1u32)),
        (1u32..=9).prop_map(|n| (1, n)),
        (1u32..=9).prop_map(|n| (n, 1)),
        (1u32..=9, 1u32..=9),
    ];
    (dims, 1u8..=4, 0u8..3).prop_flat_map(|((w, h), c, fmt)| {
        let n = (w * h * u32::from(c)) as usize;
        let texels = match fmt {
            0 => {
                proptest::collection::vec(any::<u8>(), n).prop_map(|v| Texels::U8(v.into())).boxed()
            }
            1 => proptest::collection::vec(any::<u16>(), n)
                .prop_map(|v| Texels::U16(v.into()))
                .boxed(),
            _ => proptest::collection::vec(0.0f32..100.0, n)
                .prop_map(|v| Texels::F32(v.into()))
                .boxed(),
        };
        texels.prop_map(move |t| TexelImage { width: w, height: h, channels: c, texels: t })
    })
}

/// One axis of a box: sub-texel, exactly one texel, a few texels, many periods; the
/// start ranges over negative coordinates too.
fn extent_strategy() -> impl Strategy<Value = (f64, f64)> {
    prop_oneof![
        (-40.0f64..40.0, 0.001f64..1.0).prop_map(|(a, w)| (a, a + w)),
        (-40i32..40).prop_map(|a| (f64::from(a), f64::from(a) + 1.0)),
        (-40.0f64..40.0, 1.0f64..8.0).prop_map(|(a, w)| (a, a + w)),
        (-40.0f64..40.0, 8.0f64..60.0).prop_map(|(a, w)| (a, a + w)),
    ]
}

fn check(img: &TexelImage, sat: &SummedAreaTable, b: [f64; 4]) -> Result<(), TestCaseError> {
    // The relative tolerance's floor is the image's largest value: an average of zero
    // texels is a difference of prefix sums of that size, whose f64 rounding (~1e-16 of
    // it) is not an error of the table (a floor of 1e-6 alone failed at 1e-15).
    let mut scale = 1e-6f64;
    for j in 0..img.height {
        for i in 0..img.width {
            for c in 0..img.channels as usize {
                scale = scale.max(texel(img, i, j, c).abs());
            }
        }
    }
    for ws in MODES {
        for wt in MODES {
            let got = sat.box_average(b[0], b[1], b[2], b[3], ws, wt);
            let want = brute_average(img, b, ws, wt);
            for c in 0..4 {
                let tol = 1e-9 * want[c].abs().max(scale);
                prop_assert!(
                    (got[c] - want[c]).abs() <= tol,
                    "{ws:?}/{wt:?} box {b:?} channel {c}: sat {} brute {}",
                    got[c],
                    want[c]
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn box_average_matches_brute_force(
        img in image_strategy(),
        (x0, x1) in extent_strategy(),
        (y0, y1) in extent_strategy(),
    ) {
        let sat = SummedAreaTable::new(&img);
        check(&img, &sat, [x0, y0, x1, y1])?;
    }
}

#[test]
fn named_edge_cases_match_brute_force() {
    let img = TexelImage {
        width: 3,
        height: 2,
        channels: 2,
        texels: Texels::U8(vec![0, 255, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100].into()),
    };
    let sat = SummedAreaTable::new(&img);
    for b in [
        [0.0, 0.0, 3.0, 2.0],         // the whole image
        [2.0, 1.0, 3.0, 2.0],         // the last texel exactly
        [-1.0, -1.0, 0.0, 0.0],       // one texel across both negative edges
        [2.9, 1.9, 3.1, 2.1],         // a sub-texel box straddling the far corner
        [-301.25, -7.5, 299.75, 9.0], // hundreds of periods
        [1.0, 0.5, 1.0 + 1e-7, 0.5 + 1e-7],
    ] {
        check(&img, &sat, b).unwrap();
    }
}

#[test]
fn one_texel_boxes_at_the_far_corner_of_a_4096_texture_are_exact() {
    let n = 4096u32;
    let data: Vec<u8> = (0..n * n).map(|k| (k.wrapping_mul(2_654_435_761) >> 24) as u8).collect();
    let img =
        TexelImage { width: n, height: n, channels: 1, texels: Texels::U8(data.clone().into()) };
    let sat = SummedAreaTable::new(&img);
    assert_eq!(sat.storage(), SatStorage::U32);
    let r = WrapMode::Repeat;
    for j in n - 3..n {
        for i in n - 3..n {
            let (x, y) = (f64::from(i), f64::from(j));
            let got = sat.box_average(x, y, x + 1.0, y + 1.0, r, r)[0];
            let want = f64::from(data[(j * n + i) as usize]) / 255.0;
            assert_eq!(got, want, "texel ({i}, {j})");
        }
    }
    // The whole image, and a box wrapping around the far corner, are exact too.
    let total: u64 = data.iter().map(|&v| u64::from(v)).sum();
    let all = sat.box_average(0.0, 0.0, f64::from(n), f64::from(n), r, r)[0];
    assert_eq!(all, total as f64 / 255.0 / f64::from(n * n));
    let f = f64::from(n);
    let wrapped = sat.box_average(f - 1.0, f - 1.0, f + 1.0, f + 1.0, r, r)[0];
    let corner = [(n - 1, n - 1), (0, n - 1), (n - 1, 0), (0, 0)];
    let s: u32 = corner.iter().map(|&(i, j)| u32::from(data[(j * n + i) as usize])).sum();
    assert_eq!(wrapped, f64::from(s) / 255.0 / 4.0);
}

/// A 16-bit image with values near the top of the range, so that boxes of more than
/// 65,537 texels have integer sums above 2^32.
fn bright_u16(w: u32, h: u32, c: u8, seed: u32) -> TexelImage {
    let mut x = seed | 1;
    let d = (0..w * h * u32::from(c))
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            65535 - (x >> 21) as u16
        })
        .collect();
    TexelImage { width: w, height: h, channels: c, texels: Texels::U16(d) }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Boxes whose sums exceed 2^32 on a wrapping u32 table: the coarse-table path
    /// (inside one period) and the general path (across periods) stay at 1e-9.
    #[test]
    fn large_boxes_on_16_bit_data_match_brute_force(
        w in 257u32..360, h in 257u32..360, c in 1u8..=2, seed in any::<u32>(),
        x0 in -400.0f64..400.0, y0 in -400.0f64..400.0,
        wx in prop_oneof![0.2f64..3.0, 150.0f64..350.0, 350.0f64..800.0],
        wy in prop_oneof![0.2f64..3.0, 150.0f64..350.0, 350.0f64..800.0],
    ) {
        let img = bright_u16(w, h, c, seed);
        let sat = SummedAreaTable::new(&img);
        prop_assert!(sat.coarse_tile().is_some());
        check(&img, &sat, [x0, y0, x0 + wx, y0 + wy])?;
        // The same box moved inside the first period takes the fast path.
        let (fx, fy) = (x0.rem_euclid(f64::from(w)), y0.rem_euclid(f64::from(h)));
        let inside = [fx * 0.25, fy * 0.25, (fx * 0.25 + wx).min(f64::from(w)), (fy * 0.25 + wy).min(f64::from(h))];
        check(&img, &sat, inside)?;
    }
}

#[test]
fn whole_image_sums_beyond_2_pow_32_are_exact() {
    let (w, h) = (512u32, 384u32);
    let img = TexelImage {
        width: w,
        height: h,
        channels: 1,
        texels: Texels::U16((0..w * h).map(|k| if k % 2 == 0 { 65535 } else { 65534 }).collect()),
    };
    let sat = SummedAreaTable::new(&img);
    // 65535 * 63 * (512 + 384) < 2^32 <= 65535 * 127 * (512 + 384).
    assert_eq!(sat.coarse_tile(), Some(64));
    let r = WrapMode::Repeat;
    let total = (w * h / 2) as f64 * (65535.0 + 65534.0);
    assert!(total > 4.0e9 * 3.0);
    let all = sat.box_average(0.0, 0.0, f64::from(w), f64::from(h), r, r)[0];
    let want = total / 65535.0 / f64::from(w * h);
    assert!((all - want).abs() <= 1e-15, "{all} vs {want}");
    // The last texel row by itself, far from the coarse grid's corners.
    let row = sat.box_average(0.0, f64::from(h) - 1.0, f64::from(w), f64::from(h), r, r)[0];
    assert!((row - (65535.0 + 65534.0) / 2.0 / 65535.0).abs() <= 1e-15);
}

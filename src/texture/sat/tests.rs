use super::*;

fn img(w: u32, h: u32, c: u8, d: Vec<u8>) -> TexelImage {
    TexelImage { width: w, height: h, channels: c, texels: Texels::U8(d.into()) }
}

fn u32_cells(sat: &SummedAreaTable) -> &[u32] {
    match &sat.table {
        Table::U32 { s, .. } => s,
        Table::F64(_) => panic!("integer data must use u32 cells"),
    }
}

#[test]
fn exclusive_layout_has_zero_first_row_and_column() {
    let sat = SummedAreaTable::new(&img(2, 2, 1, vec![1, 2, 3, 4]));
    // Then the padding that lets a query read four lanes at the last cell.
    assert_eq!(u32_cells(&sat), &[0, 0, 0, 0, 1, 3, 0, 4, 10, 0, 0, 0]);
}

/// A sequential exclusive prefix of channel `k` of `d` (`c` channels), in u64.
fn reference(d: &[u16], w: usize, h: usize, c: usize, k: usize) -> Vec<u64> {
    let mut s = vec![0u64; (w + 1) * (h + 1)];
    for j in 0..h {
        for i in 0..w {
            s[(j + 1) * (w + 1) + i + 1] = u64::from(d[(j * w + i) * c + k])
                + s[j * (w + 1) + i + 1]
                + s[(j + 1) * (w + 1) + i]
                - s[j * (w + 1) + i];
        }
    }
    s
}

#[test]
fn parallel_bands_match_a_sequential_prefix() {
    // Taller than several bands so the carry pass runs; selected channels (the general
    // path) and all of them (the in-order fast path), on one thread (no bands) and
    // three.
    let (w, h) = (3usize, 7 * build::MIN_BAND_ROWS + 5);
    let d: Vec<u8> = (0..w * h * 4).map(|k| (k * 37 % 251) as u8).collect();
    let wide: Vec<u16> = d.iter().map(|&v| u16::from(v)).collect();
    let cases =
        [(ChannelMask::G.union(ChannelMask::A), vec![1, 3]), (ChannelMask::ALL, vec![0, 1, 2, 3])];
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        for (mask, kept) in &cases {
            let image = img(w as u32, h as u32, 4, d.clone());
            let sat = pool.install(|| SummedAreaTable::with_channels(&image, *mask));
            assert_eq!(sat.channels(), kept.len());
            let s = u32_cells(&sat);
            for (stored, &k) in kept.iter().enumerate() {
                let want = reference(&wide, w, h, 4, k);
                for (cell, want) in want.iter().enumerate() {
                    let got = u64::from(s[cell * kept.len() + stored]);
                    assert_eq!(got, *want, "{threads} threads, cell {cell} channel {k}");
                }
            }
        }
    }
}

#[test]
fn storage_follows_data_and_channels() {
    assert_eq!(SummedAreaTable::new(&img(1, 1, 1, vec![7])).storage(), SatStorage::U32);
    let u16 = TexelImage { width: 1, height: 1, channels: 1, texels: Texels::U16(vec![7].into()) };
    assert_eq!(SummedAreaTable::new(&u16).storage(), SatStorage::U32);
    let f = TexelImage { width: 1, height: 1, channels: 1, texels: Texels::F32(vec![7.0].into()) };
    assert_eq!(SummedAreaTable::new(&f).storage(), SatStorage::F64);
    // 4x1 RGBA8: 4 bytes * 4 channels * (5 * 2) cells / 4 texels.
    let s = SummedAreaTable::new(&img(4, 1, 4, vec![0; 16]));
    assert!((s.bytes_per_texel() - 40.0).abs() < 1e-12);
    // Only G and B of metallic-roughness: half of that.
    let mr = SummedAreaTable::with_channels(&img(4, 1, 4, vec![0; 16]), ChannelMask::METAL_ROUGH);
    assert!((mr.bytes_per_texel() - 20.0).abs() < 1e-12);
}

#[test]
fn coarse_tables_appear_where_prefixes_could_overflow() {
    // 255 * 4096^2 < 2^32: plain u32.
    assert_eq!(coarse_tile(255, 4096, 4096), None);
    // 255 * 16_843_009 = 2^32 - 1 still fits; one texel more may not.
    assert_eq!(coarse_tile(255, 16_843_009, 1), None);
    assert!(coarse_tile(255, 16_843_010, 1).is_some());
    // 16-bit 2048^2: 65535 * 15 * 4096 < 2^32 <= 65535 * 31 * 4096.
    assert_eq!(coarse_tile(65535, 2048, 2048), Some(16));
    assert_eq!(coarse_tile(65535, 4096, 4096), Some(8));
    // The smallest 16-bit image that needs one: 65535 * 127 * 513 < 2^32.
    assert_eq!(coarse_tile(65535, 256, 257), Some(128));
    let u16 = TexelImage {
        width: 2048,
        height: 2048,
        channels: 1,
        texels: Texels::U16(vec![65535; 2048 * 2048].into()),
    };
    let s = SummedAreaTable::new(&u16);
    assert_eq!(s.coarse_tile(), Some(16));
    // 4 * 2049^2 + 8 * 129^2, per texel.
    let want = (4.0 * 2049.0 * 2049.0 + 8.0 * 129.0 * 129.0) / (2048.0 * 2048.0);
    assert!((s.bytes_per_texel() - want).abs() < 1e-12);
}

#[test]
fn short_buffers_and_bad_channel_counts_do_not_panic() {
    let s = SummedAreaTable::new(&img(3, 3, 9, vec![255; 2]));
    let a = s.box_average(0.0, 0.0, 3.0, 3.0, WrapMode::Repeat, WrapMode::Repeat);
    assert!(a.iter().all(|v| v.is_finite()));
}

#[test]
fn degenerate_and_huge_boxes_stay_finite() {
    let s = SummedAreaTable::new(&img(2, 1, 1, vec![0, 255]));
    let p = s.box_average(1.5, 0.5, 1.5, 0.5, WrapMode::Repeat, WrapMode::Repeat);
    assert_eq!(p[0], 1.0);
    let n = s.box_average(
        f64::NAN,
        -1e300,
        f64::INFINITY,
        1e300,
        WrapMode::Repeat,
        WrapMode::ClampToEdge,
    );
    assert!(n.iter().all(|v| v.is_finite()));
}

#[test]
fn no_channels_means_no_table() {
    let s = SummedAreaTable::with_channels(&img(2, 2, 3, vec![9; 12]), ChannelMask::NONE);
    assert_eq!((s.channels(), s.bytes_per_texel()), (0, 0.0));
    let v = s.box_average(0.0, 0.0, 1.0, 1.0, WrapMode::Repeat, WrapMode::Repeat);
    assert_eq!(v, [0.0; 4]);
}

#[test]
fn computed_rows_build_the_table_of_the_stored_image() {
    // 16-bit data large enough for a coarse table (65535 * 127 * 513 < 2^32 needs one at
    // 256 x 257), five interleaved channels of which a table keeps some, in stored order;
    // one thread and three (computed rows are built in one band either way).
    let (w, h, cs) = (256usize, 257usize, 5usize);
    let value = |k: usize| ((k * 7919) % 65536) as u16;
    let d: Vec<u16> = (0..w * h * cs).map(value).collect();
    let fill = |j: usize, row: &mut [u16]| {
        for (i, v) in row.iter_mut().enumerate() {
            *v = value(j * w * cs + i);
        }
    };
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        for sel in [vec![4], vec![0, 1, 2, 3], vec![3, 1]] {
            let sat =
                pool.install(|| SummedAreaTable::from_u16_rows(w as u32, h as u32, cs, &sel, fill));
            assert_eq!((sat.channels(), sat.coarse_tile()), (sel.len(), Some(128)));
            let s = u32_cells(&sat);
            for (stored, &k) in sel.iter().enumerate() {
                let want = reference(&d, w, h, cs, k);
                for (cell, want) in want.iter().enumerate() {
                    let got = s[cell * sel.len() + stored];
                    assert_eq!(got, *want as u32, "{threads} threads, cell {cell} channel {k}");
                }
                // A box over the whole image needs the coarse table: its average is the
                // exact mean of the channel, in stored order in the result.
                let a = sat.box_average(
                    0.0,
                    0.0,
                    w as f64,
                    h as f64,
                    WrapMode::Repeat,
                    WrapMode::Repeat,
                );
                let mean = want[want.len() - 1] as f64 / (w * h) as f64 / 65535.0;
                assert!((a[stored] - mean).abs() < 1e-12, "channel {k}: {} vs {mean}", a[stored]);
            }
        }
    }
}

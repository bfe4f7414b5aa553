//! Texture filtering speed: SAT build throughput and per-query cost of each filter for
//! footprints from 1 to 1,000,000 texels, plus each structure's bytes per texel, and the
//! anisotropic SAT's cost on long diagonal footprints (anisotropy 4, 16, 64) next to the
//! single-box SAT and EWA; the raw single-box query (`sat_box_rgba`) and the anisotropic
//! lookup on a table in cache (`anisotropic_256_texels_cached`).
//!
//! Run briefly: `cargo bench --no-default-features --bench texture -- --warm-up-time 1 --measurement-time 3`
//! On a shared machine, `SATRENDER_BENCH_CLOCK=cpu` measures process CPU time instead of
//! wall time ([`cpu_time`]).

#[path = "support/cpu_time.rs"]
mod cpu_time;

use cpu_time::CpuTime;
use criterion::measurement::Measurement;
use criterion::{black_box, BenchmarkId, Criterion, Throughput};
use glam::DVec2;
use glam::Vec2;
use satrender::footprint::{BundleCase, UvFootprint};
use satrender::texture::filter::{Filter, SatFilter, TexelFootprint, MAX_SLICES};
use satrender::texture::mip_chain::MipChain;
use satrender::texture::sat::SummedAreaTable;
use satrender::texture::{
    ColorSpace, FilterKind, PreparedTexture, Sampler, TexelImage, Texels, Texture, WrapMode,
};
use std::sync::Arc;

const SIZE: u32 = 2048;

fn rgba8(size: u32) -> TexelImage {
    let n = (size * size * 4) as usize;
    // Deterministic noise so no filter can shortcut on structure.
    let mut x = 0x9E37_79B9u32;
    let d = (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            (x >> 24) as u8
        })
        .collect();
    TexelImage { width: size, height: size, channels: 4, texels: Texels::U8(d) }
}

/// `rgba8`'s RGB as 16-bit values (what sRGB textures decode to).
fn rgb16(size: u32) -> TexelImage {
    let Texels::U8(d) = rgba8(size).texels else { unreachable!("8-bit noise") };
    let d =
        d.chunks_exact(4).flat_map(|t| [t[0], t[1], t[2]]).map(|v| u16::from(v) * 257).collect();
    TexelImage { width: size, height: size, channels: 3, texels: Texels::U16(d) }
}

fn sat_build<M: Measurement>(c: &mut Criterion<M>) {
    let (img, img16) = (rgba8(SIZE), rgb16(SIZE));
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a 1-thread pool");
    let mut g = c.benchmark_group("sat_build");
    g.sample_size(10);
    g.throughput(Throughput::Elements(u64::from(SIZE * SIZE)));
    g.bench_function("2048x2048_rgba8", |b| b.iter(|| black_box(SummedAreaTable::new(&img))));
    g.bench_function("2048x2048_rgba8_1_thread", |b| {
        b.iter(|| one.install(|| black_box(SummedAreaTable::new(&img))))
    });
    g.bench_function("2048x2048_rgb16_1_thread", |b| {
        b.iter(|| one.install(|| black_box(SummedAreaTable::new(&img16))))
    });
    g.finish();
}

/// 1024 square footprints of `area` texels at scattered centres, slightly rotated.
fn footprints(area: f64, size: u32) -> Vec<UvFootprint> {
    let side = area.sqrt() as f32 / size as f32;
    (0..1024)
        .map(|k| {
            let t = k as f32;
            let c = Vec2::new((t * 0.618_034).fract(), (t * 0.414_214).fract());
            let (s, co) = (t * 0.1).sin_cos();
            let dx = Vec2::new(co, s) * side;
            let dy = Vec2::new(-s, co) * side;
            let h = |a: f32, b: f32| c + 0.5 * (a * dx + b * dy);
            UvFootprint {
                center: c,
                corners: [h(-1.0, -1.0), h(1.0, -1.0), h(1.0, 1.0), h(-1.0, 1.0)],
                case: BundleCase::FourCorners,
            }
        })
        .collect()
}

fn queries<M: Measurement>(c: &mut Criterion<M>) {
    let all = [FilterKind::Sat, FilterKind::Bilinear, FilterKind::Trilinear, FilterKind::Ewa];
    queries_of(c, "query", rgba8(SIZE), &all);
    // 16-bit RGB: boxes of more than 65,537 texels read the coarse table.
    queries_of(c, "query_rgb16", rgb16(SIZE), &[FilterKind::Sat]);
    // A 128 x 128 texture: the table stays in cache, so this is the query's own cost.
    queries_of(c, "query_cached", rgba8(128), &[FilterKind::Sat]);
}

fn queries_of<M: Measurement>(
    c: &mut Criterion<M>,
    group: &str,
    image: TexelImage,
    kinds: &[FilterKind],
) {
    let tex = Arc::new(Texture {
        name: "noise".into(),
        image,
        sampler: Sampler {
            wrap_s: WrapMode::Repeat,
            wrap_t: WrapMode::Repeat,
            mag_filter: None,
            min_filter: None,
        },
        source_color_space: ColorSpace::Linear,
        channels_used: satrender::texture::ChannelMask::ALL,
    });
    let prepared: Vec<PreparedTexture> =
        kinds.iter().map(|&k| PreparedTexture::new(tex.clone(), k)).collect();
    for p in &prepared {
        println!(
            "{group}: bytes per texel, {:?}, {}x{}: {:.3}",
            p.kind(),
            tex.image.width,
            tex.image.height,
            p.bytes_per_texel()
        );
    }
    let mut g = c.benchmark_group(group);
    let size = tex.image.width;
    for area in [1.0, 16.0, 256.0, 4096.0, 1_000_000.0] {
        if f64::from(size * size) < area {
            continue;
        }
        let fps = footprints(area, size);
        for p in &prepared {
            let id = BenchmarkId::new(format!("{:?}", p.kind()), area as u64);
            g.bench_with_input(id, &fps, |b, fps| {
                let mut i = 0usize;
                b.iter(|| {
                    i = (i + 1) & 1023;
                    black_box(p.sample(&fps[i]))
                })
            });
        }
    }
    g.finish();
}

/// 1024 footprints of 256 texels with the given anisotropy, at 20 to 70 degrees to the
/// texture axes, in texel space.
fn anisotropic_footprints(ratio: f64) -> Vec<TexelFootprint> {
    let minor = (256.0 / ratio).sqrt();
    (0..1024)
        .map(|k| {
            let t = f64::from(k);
            let c = DVec2::new((t * 0.618_034).fract(), (t * 0.414_214).fract()) * f64::from(SIZE);
            let a = (20.0 + 50.0 * (t * 0.754_877).fract()).to_radians();
            let (u, v) = (DVec2::new(a.cos(), a.sin()), DVec2::new(-a.sin(), a.cos()));
            let (dx, dy) = (u * minor * ratio, v * minor);
            let h = |p: f64, q: f64| c + 0.5 * (p * dx + q * dy);
            TexelFootprint {
                center: c,
                corners: [h(-1.0, -1.0), h(1.0, -1.0), h(1.0, 1.0), h(-1.0, 1.0)],
            }
        })
        .collect()
}

fn anisotropic<M: Measurement>(c: &mut Criterion<M>) {
    let img = rgba8(SIZE);
    let (r, sat) = (WrapMode::Repeat, SummedAreaTable::new(&img));
    let filters: [(&str, Box<dyn Filter>); 3] = [
        ("sat", Box::new(SatFilter::with_max_boxes(sat.clone(), r, r, MAX_SLICES))),
        ("sat_single_box", Box::new(SatFilter::with_max_boxes(sat, r, r, 1))),
        ("ewa", Box::new(satrender::texture::filter::EwaFilter::new(MipChain::new(&img), r, r))),
    ];
    let mut g = c.benchmark_group("anisotropic_256_texels");
    for ratio in [4.0, 16.0, 64.0] {
        let fps = anisotropic_footprints(ratio);
        for (name, f) in &filters {
            g.bench_with_input(BenchmarkId::new(*name, ratio as u64), &fps, |b, fps| {
                let mut i = 0usize;
                b.iter(|| {
                    i = (i + 1) & 1023;
                    black_box(f.filter(&fps[i]))
                })
            });
        }
    }
    g.finish();
}

/// The raw single-box query (`SummedAreaTable::box_average`, RGBA): 1024 boxes of
/// `side x side` texels at scattered positions with fractional edges, inside one
/// period (the fast path), on a 2048^2 table and on a 128^2 one that stays in cache.
fn sat_box<M: Measurement>(c: &mut Criterion<M>) {
    let r = WrapMode::Repeat;
    let mut g = c.benchmark_group("sat_box_rgba");
    for size in [SIZE, 128] {
        let sat = SummedAreaTable::new(&rgba8(size));
        for side in [1.0, 4.0, 16.0] {
            let n = f64::from(size) - side - 1.0;
            let boxes: Vec<[f64; 4]> = (0..1024)
                .map(|k| {
                    let t = f64::from(k);
                    let (x, y) = ((t * 0.618_034).fract() * n, (t * 0.414_214).fract() * n);
                    [x + 0.3, y + 0.6, x + 0.3 + side, y + 0.6 + side * 0.75]
                })
                .collect();
            let id = BenchmarkId::new(format!("{size}x{size}"), side as u64);
            g.bench_with_input(id, &boxes, |b, boxes| {
                let mut i = 0usize;
                b.iter(|| {
                    i = (i + 1) & 1023;
                    let [x0, y0, x1, y1] = boxes[i];
                    black_box(sat.box_average(x0, y0, x1, y1, r, r))
                })
            });
        }
    }
    g.finish();
}

/// The anisotropic lookup on a 128^2 table (in cache): the filter's own cost without
/// the memory traffic of the 2048^2 rows of `anisotropic`.
fn anisotropic_cached<M: Measurement>(c: &mut Criterion<M>) {
    let r = WrapMode::Repeat;
    let f = SatFilter::new(SummedAreaTable::new(&rgba8(128)), r, r);
    let mut g = c.benchmark_group("anisotropic_256_texels_cached");
    for ratio in [4.0, 16.0] {
        // The same footprints moved into the 128^2 texture (wrapping would leave the
        // fast path for some).
        let fps: Vec<TexelFootprint> = anisotropic_footprints(ratio)
            .into_iter()
            .map(|fp| {
                let c = fp.center.rem_euclid(DVec2::splat(48.0)) + DVec2::splat(40.0);
                let d = c - fp.center;
                TexelFootprint { center: c, corners: fp.corners.map(|k| k + d) }
            })
            .collect();
        g.bench_with_input(BenchmarkId::new("sat", ratio as u64), &fps, |b, fps| {
            let mut i = 0usize;
            b.iter(|| {
                i = (i + 1) & 1023;
                black_box(f.filter(&fps[i]))
            })
        });
    }
    g.finish();
}

fn run<M: Measurement>(mut c: Criterion<M>) {
    sat_build(&mut c);
    sat_box(&mut c);
    queries(&mut c);
    anisotropic_cached(&mut c);
    anisotropic(&mut c);
    c.final_summary();
}

fn main() {
    if CpuTime::selected() {
        run(Criterion::default().with_measurement(CpuTime::default()).configure_from_args());
    } else {
        run(Criterion::default().configure_from_args());
    }
}

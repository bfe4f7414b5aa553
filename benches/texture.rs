//! Texture filtering speed: SAT build throughput and per-query cost of each filter for
//! footprints from 1 to 1,000,000 texels, plus each structure's bytes per texel, and the
//! anisotropic SAT's cost on long diagonal footprints (anisotropy 4, 16, 64) next to the
//! single-box SAT and EWA.
//!
//! Run briefly: `cargo bench --no-default-features --bench texture -- --warm-up-time 1 --measurement-time 3`

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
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

fn sat_build(c: &mut Criterion) {
    let img = rgba8(SIZE);
    let mut g = c.benchmark_group("sat_build");
    g.sample_size(10);
    g.throughput(Throughput::Elements(u64::from(SIZE * SIZE)));
    g.bench_function("2048x2048_rgba8", |b| b.iter(|| black_box(SummedAreaTable::new(&img))));
    g.finish();
}

/// 1024 square footprints of `area` texels at scattered centres, slightly rotated.
fn footprints(area: f64) -> Vec<UvFootprint> {
    let side = area.sqrt() as f32 / SIZE as f32;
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

fn queries(c: &mut Criterion) {
    let tex = Arc::new(Texture {
        name: "noise".into(),
        image: rgba8(SIZE),
        sampler: Sampler {
            wrap_s: WrapMode::Repeat,
            wrap_t: WrapMode::Repeat,
            mag_filter: None,
            min_filter: None,
        },
        source_color_space: ColorSpace::Linear,
    });
    let kinds = [FilterKind::Sat, FilterKind::Bilinear, FilterKind::Trilinear, FilterKind::Ewa];
    let prepared: Vec<PreparedTexture> =
        kinds.iter().map(|&k| PreparedTexture::new(tex.clone(), k)).collect();
    for p in &prepared {
        println!("bytes per texel, {:?}, 2048x2048 RGBA8: {:.3}", p.kind(), p.bytes_per_texel());
    }
    let mut g = c.benchmark_group("query");
    for area in [1.0, 16.0, 256.0, 4096.0, 1_000_000.0] {
        let fps = footprints(area);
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

fn anisotropic(c: &mut Criterion) {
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

criterion_group!(benches, sat_build, queries, anisotropic);
criterion_main!(benches);

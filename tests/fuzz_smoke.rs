//! A short, stable-toolchain run of the fuzz targets' checks (`fuzz/src/`): the load
//! check over every corpus file and random mutations of them, and the SAT and
//! footprint checks over random inputs. The real fuzzing is `cargo +nightly fuzz run`
//! (see `fuzz/README.md`); this keeps the properties in `cargo test`.

#[path = "../fuzz/src/footprint.rs"]
mod footprint;
#[path = "../fuzz/src/input.rs"]
mod input;
#[path = "../fuzz/src/load.rs"]
mod load;
#[path = "../fuzz/src/sat.rs"]
mod sat;

mod corpus;

use proptest::collection::vec;
use proptest::prelude::*;

/// The corpus's opened files small enough to be fuzz seeds.
fn seeds() -> Vec<&'static [u8]> {
    corpus::cached()
        .iter()
        .map(|c| c.files[0].1.as_slice())
        .filter(|b| b.len() <= 1 << 20)
        .collect()
}

#[test]
fn load_check_holds_on_every_corpus_file() {
    for seed in seeds() {
        load::check(seed);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn load_check_holds_on_mutated_seeds(
        pick in any::<prop::sample::Index>(),
        flips in vec((any::<prop::sample::Index>(), any::<u8>()), 0..8),
        cut in any::<prop::sample::Index>(),
        do_cut in any::<bool>(),
    ) {
        let all = seeds();
        let mut bytes = all[pick.index(all.len())].to_vec();
        if !bytes.is_empty() {
            for (at, x) in &flips {
                let i = at.index(bytes.len());
                bytes[i] ^= x;
            }
            if do_cut {
                bytes.truncate(cut.index(bytes.len()));
            }
        }
        load::check(&bytes);
    }

    #[test]
    fn sat_check_holds(data in vec(any::<u8>(), 0..1200)) {
        sat::check(&data);
    }

    #[test]
    fn footprint_check_holds(data in vec(any::<u8>(), 0..256)) {
        footprint::check(&data);
    }
}

/// Fuzzer finding (sat_query, artifact crash-8802f015...): an inverted box of width
/// -7.08e-15 texels returns an average above the largest texel, because the wrapped
/// prefix difference's rounding noise is divided by the tiny extent. The SAT filter
/// never asks for such a box (it widens every side to a texel); `box_average` is public.
/// Fixed in main by ae829b3 (slivers within 1e-9 of their magnitude are points).
#[test]
fn sat_sliver_box_stays_within_the_texel_range() {
    use satrender::texture::sat::SummedAreaTable;
    use satrender::texture::{TexelImage, Texels, WrapMode};
    let img =
        TexelImage { width: 2, height: 1, channels: 1, texels: Texels::U8(vec![0, 255].into()) };
    let sat = SummedAreaTable::new(&img);
    let v = sat.box_average(
        0.0,
        0.0,
        -7.0777802022026215e-15,
        0.0,
        WrapMode::Repeat,
        WrapMode::ClampToEdge,
    );
    assert!((0.0..=1.0).contains(&v[0]), "average {} outside [0, 1]", v[0]);
}

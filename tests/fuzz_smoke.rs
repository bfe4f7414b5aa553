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

//! Footprints from random pixel bundles are always finite.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    satrender_fuzz::footprint::check(data);
});

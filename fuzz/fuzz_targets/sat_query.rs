//! Summed-area-table box queries with random textures, boxes and wrap modes against a
//! brute-force sum.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    satrender_fuzz::sat::check(data);
});

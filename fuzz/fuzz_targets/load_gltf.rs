//! glTF/GLB loading from arbitrary bytes: never a panic, and a scene that loads
//! satisfies the invariants the renderer relies on.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    satrender_fuzz::load::check(data);
});

//! The properties the fuzz targets check, one module per target. Each `check` panics
//! when a property fails (libFuzzer records the input); `tests/fuzz_smoke.rs` in the
//! main crate runs the same modules on stable with generated inputs.
#![warn(missing_docs)]

pub mod footprint;
pub mod input;
pub mod load;
pub mod sat;

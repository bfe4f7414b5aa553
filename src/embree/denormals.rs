//! Flush-to-zero and denormals-are-zero for the tracing threads.
//!
//! Embree's performance advice: set the FTZ and DAZ bits of MXCSR on every thread that
//! calls into Embree, because denormal arithmetic in traversal is very slow. The
//! `_MM_SET_FLUSH_ZERO_MODE` / `_mm_setcsr` intrinsics are deprecated in Rust, so this
//! uses `stmxcsr` / `ldmxcsr` directly. It changes floating-point behaviour of all code
//! on that thread (denormal inputs read as zero, denormal results become zero), which is
//! what a renderer wants; call it once per worker thread, e.g. from rayon's
//! `start_handler` via [`crate::accel::prepare_thread`].

/// MXCSR bit 15: flush denormal results to zero (Intel SDM vol. 1, 10.2.3.3).
#[cfg(all(any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse"))]
const FTZ: u32 = 1 << 15;
/// MXCSR bit 6: treat denormal inputs as zero (Intel SDM vol. 1, 10.2.3.4).
#[cfg(all(any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse"))]
const DAZ: u32 = 1 << 6;

/// Reads MXCSR.
#[cfg(all(any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse"))]
fn read_mxcsr() -> u32 {
    let mut csr: u32 = 0;
    // SAFETY: `stmxcsr` stores the 32-bit MXCSR to the given address, which is a valid,
    // writable, 4-byte aligned local; it touches no other state (SSE is enabled by cfg).
    unsafe {
        std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack, preserves_flags));
    }
    csr
}

/// Sets FTZ and DAZ in this thread's MXCSR (no-op on targets without SSE).
#[cfg(all(any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse"))]
pub fn set_denormals_flush() {
    let csr = read_mxcsr() | FTZ | DAZ;
    // SAFETY: `ldmxcsr` loads MXCSR from a valid, 4-byte aligned local. The new value is
    // the current one with two control bits set, both defined on every SSE CPU (DAZ on all
    // x86-64 CPUs and SSE2 CPUs), so no reserved bit is set and it cannot fault.
    unsafe {
        std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly));
    }
}

/// Whether FTZ and DAZ are both set on this thread.
#[cfg(all(any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse"))]
pub fn denormals_flushed() -> bool {
    read_mxcsr() & (FTZ | DAZ) == FTZ | DAZ
}

/// Sets FTZ and DAZ in this thread's MXCSR (no-op on targets without SSE).
#[cfg(not(all(any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse")))]
pub fn set_denormals_flush() {}

/// Whether FTZ and DAZ are both set on this thread (always false without SSE).
#[cfg(not(all(any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse")))]
pub fn denormals_flushed() -> bool {
    false
}

#[cfg(all(test, any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse"))]
mod tests {
    use super::*;
    use std::hint::black_box;

    #[test]
    fn flushes_denormals_on_this_thread_only() {
        std::thread::spawn(|| {
            let tiny = black_box(f32::MIN_POSITIVE);
            assert!(!denormals_flushed());
            assert!(black_box(tiny * 0.5) > 0.0, "denormal result before FTZ");
            set_denormals_flush();
            assert!(denormals_flushed());
            assert_eq!(black_box(tiny * 0.5), 0.0, "FTZ flushes the denormal result");
            let denormal = black_box(f32::from_bits(1));
            assert_eq!(black_box(denormal * 1.0e30), 0.0, "DAZ reads the input as 0");
        })
        .join()
        .unwrap();
        std::thread::spawn(|| assert!(!denormals_flushed())).join().unwrap();
    }
}

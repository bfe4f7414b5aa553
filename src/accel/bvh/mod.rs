//! Pure-Rust wide BVH backend (binned SAH build, SIMD packet traversal).

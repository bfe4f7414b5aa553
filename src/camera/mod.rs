//! Cameras and per-pixel ray bundles (centre + four corners).

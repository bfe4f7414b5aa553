//! The Embree backend of [`super::Accel`].

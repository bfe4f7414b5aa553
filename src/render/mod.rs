//! The renderer: tiles, bundles, footprints, shading, into a film.

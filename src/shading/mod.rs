//! glTF metallic-roughness shading, lights and shadow rays.

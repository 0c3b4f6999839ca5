//! The WGSL sources of the pipelines, compiled in: a leaf that `gpu.rs` builds from and the
//! tests validate with naga, apart from `render/mod.rs`, which re-exports both.

/// WGSL sources of every pipeline, by file name (validated by naga in the tests).
pub const SHADERS: [(&str, &str); 3] = [
    ("mesh.wgsl", include_str!("../../shaders/mesh.wgsl")),
    ("line.wgsl", include_str!("../../shaders/line.wgsl")),
    ("blit.wgsl", include_str!("../../shaders/blit.wgsl")),
];

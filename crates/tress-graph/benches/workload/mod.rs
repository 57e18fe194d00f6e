//! The per-point workload shared by the graph benchmark and the profiling example, so both
//! measure the same thing.

use glam::Vec2;
use tress_graph::ShadingContext;

/// A varying graph with 10 map nodes (per point and per strand) feeding every lobe.
pub const VARYING: &str = include_str!("../varying.json");

/// 1024 shading contexts: 64 strands × 16 points along each, with spread root UVs.
pub fn contexts() -> Vec<ShadingContext> {
    (0..1024u32)
        .map(|k| ShadingContext {
            strand: k / 16,
            t: (k % 16) as f32 / 15.0,
            root_uv: Vec2::new((k % 37) as f32 / 37.0, (k % 41) as f32 / 41.0),
            ..Default::default()
        })
        .collect()
}

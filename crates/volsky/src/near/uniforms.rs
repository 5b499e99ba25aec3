//! The near level's uniform: `GpuNear`, built from `NearSetup`.

use super::NearSetup;
use bytemuck::{Pod, Zeroable};

/// Twin: WGSL `NearParams`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuNear {
    pub froxels: [u32; 3],
    pub light_capacity: u32,
    pub clusters: [u32; 3],
    /// A froxel's width at the screen's centre. units: rad
    pub froxel_angle: f32,
    pub cluster_froxels: [u32; 3],
    pub jitter: f32,
    /// units: m
    pub split: f32,
    /// units: m
    pub depth_scale: f32,
    /// Where the blend zone before the split starts. units: m
    pub blend_start: f32,
    /// The depth slice that --debug froxels shows.
    pub debug_slice: u32,
    /// quality.halo_froxels, 0 = no halos. units: froxels
    pub halo_froxels: f32,
    pub _pad0: f32,
    pub _pad1: f32,
    pub _pad2: f32,
}

impl From<&NearSetup> for GpuNear {
    fn from(n: &NearSetup) -> Self {
        Self {
            froxels: n.froxels.to_array(),
            light_capacity: n.light_capacity,
            clusters: n.clusters.to_array(),
            froxel_angle: n.froxel_angle as f32,
            cluster_froxels: n.cluster_froxels.to_array(),
            jitter: n.jitter as f32,
            split: n.split as f32,
            depth_scale: n.depth_scale as f32,
            blend_start: n.blend_start as f32,
            debug_slice: n.debug_slice.unwrap_or(0),
            halo_froxels: n.halo_froxels as f32,
            _pad0: 0.0,
            _pad1: 0.0,
            _pad2: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders::{assert_layout, field_offsets as fields};
    use std::mem::size_of;

    #[test]
    fn gpu_near_matches_wgsl() {
        let rust = fields!(GpuNear; froxels, light_capacity, clusters, froxel_angle, cluster_froxels, jitter, split,
            depth_scale, blend_start, debug_slice, halo_froxels, _pad0, _pad1, _pad2);
        assert_layout("froxel_lighting", "NearParams", rust, size_of::<GpuNear>());
    }
}

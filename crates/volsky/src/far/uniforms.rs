//! The far level's uniform: `GpuFar`, built from `FarSetup`.

use super::{FarFog, FarSetup};
use crate::resources::media::{GpuFogGrid, GpuHeightFog};
use bytemuck::{Pod, Zeroable};

/// Twin: WGSL `FarParams`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuFar {
    /// x w, y w of the homogeneous epipole (far::epipolar::Epipolar::epipole).
    pub epipole: [f32; 2],
    pub screen_size: [f32; 2],
    pub slices: u32,
    pub samples_per_slice: u32,
    pub initial_sample_step: u32,
    pub far_steps: u32,
    pub refinement_threshold: f32,
    pub start_distance: f32,
    pub tree_leaves: u32,
    pub tree_levels: u32,
    pub far_point_distance: f32,
    pub debug_view: u32,
    pub inscatter_refinement_threshold: f32,
    /// w of the homogeneous epipole: 0 at infinity.
    pub epipole_w: f32,
    /// Cosines of the view zenith angle between which a pixel's ray passes
    /// within the horizon band and marches its own ray.
    pub horizon_mu_min: f32,
    pub horizon_mu_max: f32,
    /// Relative in-scattering difference between a pixel's neighbouring
    /// samples above which it marches its own ray; 0 off.
    pub pixel_refinement_threshold: f32,
    /// 1: sky rays that do not descend come from the sky-view table
    /// (far::FarSetup::sky_view).
    pub sky_view: u32,
    /// The sky-view table's frame (far::sky_view::SkyViewFrame).
    pub sky_view_up: [f32; 3],
    /// units: rad
    pub sky_view_horizon_zenith: f32,
    pub sky_view_towards_sun: [f32; 3],
    pub _pad0: f32,
    pub fog: GpuFarFog,
}

/// Twin: WGSL `FarFog`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuFarFog {
    pub height_fog: GpuHeightFog,
    pub shadow: GpuFogGrid,
    pub density: GpuFogGrid,
    /// units: m
    pub blend_start: f32,
    /// units: m
    pub blend_end: f32,
    pub _pad0: u32,
    pub _pad1: u32,
}

impl From<&FarFog> for GpuFarFog {
    fn from(f: &FarFog) -> Self {
        Self {
            height_fog: GpuHeightFog::from(&f.height_fog),
            shadow: GpuFogGrid::from(f.shadow.as_ref()),
            density: GpuFogGrid::from(f.density.as_ref()),
            blend_start: f.blend.0 as f32,
            blend_end: f.blend.1 as f32,
            _pad0: 0,
            _pad1: 0,
        }
    }
}

impl From<&FarSetup> for GpuFar {
    fn from(f: &FarSetup) -> Self {
        Self {
            epipole: f.epipolar.epipole.truncate().as_vec2().to_array(),
            screen_size: f.epipolar.screen.as_vec2().to_array(),
            slices: f.epipolar.slices,
            samples_per_slice: f.epipolar.samples_per_slice,
            initial_sample_step: f.initial_sample_step,
            far_steps: f.far_steps,
            refinement_threshold: f.refinement_threshold as f32,
            start_distance: f.start_distance as f32,
            tree_leaves: f.tree_leaves,
            tree_levels: f.tree_leaves.trailing_zeros(),
            far_point_distance: f.far_point_distance as f32,
            debug_view: f.debug_view as u32,
            inscatter_refinement_threshold: f.inscatter_refinement_threshold as f32,
            epipole_w: f.epipolar.epipole.z as f32,
            horizon_mu_min: f.horizon_mu.0 as f32,
            horizon_mu_max: f.horizon_mu.1 as f32,
            pixel_refinement_threshold: f.pixel_refinement_threshold as f32,
            sky_view: f.sky_view as u32,
            sky_view_up: f.sky_view_frame.up.as_vec3().to_array(),
            sky_view_horizon_zenith: f.sky_view_frame.horizon_zenith as f32,
            sky_view_towards_sun: f.sky_view_frame.towards_sun.as_vec3().to_array(),
            _pad0: 0.0,
            fog: GpuFarFog::from(&f.fog),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders::{assert_layout, field_offsets as fields};
    use std::mem::size_of;

    #[test]
    fn gpu_far_matches_wgsl() {
        let rust = fields!(GpuFar; epipole, screen_size, slices, samples_per_slice,
            initial_sample_step, far_steps, refinement_threshold, start_distance, tree_leaves,
            tree_levels, far_point_distance, debug_view, inscatter_refinement_threshold, epipole_w, horizon_mu_min, horizon_mu_max, pixel_refinement_threshold, sky_view,
            sky_view_up, sky_view_horizon_zenith, sky_view_towards_sun, _pad0, fog);
        assert_layout("march", "FarParams", rust, size_of::<GpuFar>());
        let rust = fields!(GpuFarFog; height_fog, shadow, density, blend_start, blend_end, _pad0, _pad1);
        assert_layout("march", "FarFog", rust, size_of::<GpuFarFog>());
    }
}

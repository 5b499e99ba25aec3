//! The group-0 uniforms: `#[repr(C)]` structs uploaded to the GPU, built
//! with `From` from the settings (params) and the frame's setup (world).
//! Each mirrors a WGSL struct in shaders/common/types.wgsl field by field;
//! the tests below check that with naga. Stage uniforms live with their
//! stage (far::uniforms::GpuFar).

use crate::params::{Atmosphere, Exposure};
use crate::world::FrameSetup;
use bytemuck::{Pod, Zeroable};

fn f3(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

/// Twin: WGSL `AtmosphereParams`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuAtmosphere {
    pub rayleigh_scattering: [f32; 3],
    pub bottom_radius: f32,
    pub mie_scattering: [f32; 3],
    pub top_radius: f32,
    pub mie_extinction: [f32; 3],
    pub rayleigh_scale_height: f32,
    pub ozone_absorption: [f32; 3],
    pub mie_scale_height: f32,
    pub solar_irradiance: [f32; 3],
    pub mie_g: f32,
    pub ozone_center_altitude: f32,
    pub ozone_half_width: f32,
    pub sun_angular_radius: f32,
    pub ground_albedo: f32,
    /// 1 with multiple scattering, 0 without.
    pub multiple_scattering: f32,
    pub _pad0: f32,
    pub _pad1: f32,
    pub _pad2: f32,
}

impl From<&Atmosphere> for GpuAtmosphere {
    fn from(a: &Atmosphere) -> Self {
        Self {
            rayleigh_scattering: f3(a.rayleigh_scattering),
            bottom_radius: a.bottom_radius_m as f32,
            mie_scattering: f3(a.mie_scattering),
            top_radius: a.top_radius_m as f32,
            mie_extinction: f3(a.mie_extinction),
            rayleigh_scale_height: a.rayleigh_scale_height_m as f32,
            ozone_absorption: f3(a.ozone_absorption),
            mie_scale_height: a.mie_scale_height_m as f32,
            solar_irradiance: f3(a.solar_irradiance),
            mie_g: a.mie_g as f32,
            ozone_center_altitude: a.ozone_center_altitude_m as f32,
            ozone_half_width: a.ozone_half_width_m as f32,
            sun_angular_radius: a.sun_angular_radius_rad() as f32,
            ground_albedo: a.ground_albedo as f32,
            multiple_scattering: if a.multiple_scattering { 1.0 } else { 0.0 },
            _pad0: 0.0,
            _pad1: 0.0,
            _pad2: 0.0,
        }
    }
}

/// Twin: WGSL `FrameParams`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuFrame {
    pub clip_from_camera: [[f32; 4]; 4],
    pub camera_from_clip: [[f32; 4]; 4],
    pub light_from_camera: [[f32; 4]; 4],
    pub planet_center: [f32; 3],
    pub exposure: f32,
    pub sun_direction: [f32; 3],
    pub shadow_bias: f32,
    pub camera_position: [f32; 3],
    pub tonemap: u32,
    pub terrain_origin: [f32; 2],
    pub terrain_cell_size: f32,
    pub terrain_resolution: u32,
    pub viewport_size: [f32; 2],
    pub steps: u32,
    pub shadow_map_size: u32,
    pub shadow_normal_offset: f32,
    /// 1: the composite meters the exposure from the frame; 0: `exposure`.
    pub auto_exposure: u32,
    /// units: EV
    pub exposure_compensation_ev: f32,
    /// units: EV
    pub auto_exposure_min_ev100: f32,
    /// units: EV
    pub auto_exposure_max_ev100: f32,
    /// Brute force's march steps per chunk (world::media).
    pub brute_chunk_steps: u32,
    pub _pad1: f32,
    pub _pad2: f32,
}

impl From<&FrameSetup> for GpuFrame {
    fn from(s: &FrameSetup) -> Self {
        let (exposure, auto, (compensation, min_ev, max_ev)) = match s.exposure {
            Exposure::Fixed(k) => (k, 0, (0.0, 0.0, 0.0)),
            Exposure::Ev100(ev) => (crate::reference::tonemap::exposure_from_ev100(ev), 0, (0.0, 0.0, 0.0)),
            Exposure::Auto { compensation_ev, min_ev100, max_ev100 } => {
                (0.0, 1, (compensation_ev, min_ev100, max_ev100))
            }
        };
        Self {
            clip_from_camera: s.clip_from_camera.as_mat4().to_cols_array_2d(),
            camera_from_clip: s.camera_from_clip.as_mat4().to_cols_array_2d(),
            light_from_camera: s.light_from_camera.as_mat4().to_cols_array_2d(),
            planet_center: s.planet_center.as_vec3().to_array(),
            exposure: exposure as f32,
            sun_direction: s.sun_direction.as_vec3().to_array(),
            shadow_bias: s.shadow_bias as f32,
            camera_position: s.camera_position.as_vec3().to_array(),
            tonemap: s.tonemap as u32,
            terrain_origin: s.terrain_origin.as_vec2().to_array(),
            terrain_cell_size: s.terrain_cell_size as f32,
            terrain_resolution: s.terrain_resolution,
            viewport_size: [s.width as f32, s.height as f32],
            steps: s.steps,
            shadow_map_size: s.shadow_map_size,
            shadow_normal_offset: s.shadow_normal_offset as f32,
            auto_exposure: auto,
            exposure_compensation_ev: compensation as f32,
            auto_exposure_min_ev100: min_ev as f32,
            auto_exposure_max_ev100: max_ev as f32,
            brute_chunk_steps: s.brute_chunk_steps,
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
    fn gpu_atmosphere_matches_wgsl() {
        let rust = fields!(GpuAtmosphere; rayleigh_scattering, bottom_radius, mie_scattering,
            top_radius, mie_extinction, rayleigh_scale_height, ozone_absorption, mie_scale_height,
            solar_irradiance, mie_g, ozone_center_altitude, ozone_half_width, sun_angular_radius, ground_albedo,
            multiple_scattering, _pad0, _pad1, _pad2);
        assert_layout("brute", "AtmosphereParams", rust, size_of::<GpuAtmosphere>());
    }

    #[test]
    fn gpu_frame_matches_wgsl() {
        let rust = fields!(GpuFrame; clip_from_camera, camera_from_clip, light_from_camera,
            planet_center, exposure, sun_direction, shadow_bias, camera_position, tonemap,
            terrain_origin, terrain_cell_size, terrain_resolution, viewport_size, steps,
            shadow_map_size, shadow_normal_offset, auto_exposure, exposure_compensation_ev,
            auto_exposure_min_ev100, auto_exposure_max_ev100, brute_chunk_steps, _pad1, _pad2);
        assert_layout("brute", "FrameParams", rust, size_of::<GpuFrame>());
    }
}

//! The CPU brute-force renderer: the same integral as the GPU's brute pass,
//! per pixel in f64 (with the scene's fog and lights where it has any), over the same terrain triangles (ray-cast instead of
//! rasterised), with shadow-map visibility (the GPU's map, read back) or
//! exact visibility (a ray cast towards the sun).

use super::atmosphere::{sun_disk_radiance, SunTransmittance};
use super::ray::get_ray_segment;
use super::shadow::{shadow_map_visibility, ShadowMapData};
use super::single_scattering::integrate_single_scattering;
use super::surface::shade_surface;
use super::tonemap::{display_encode, log_average_luminance, resolve_exposure, ExposureReading};
use crate::params::Scene;
use crate::world::{FrameSetup, Heightfield};
use glam::{DVec2, DVec3};
use rayon::prelude::*;

pub enum Visibility<'a> {
    /// The GPU's shadow map and its test (2x2 PCF).
    ShadowMap(ShadowMapData<'a>),
    /// Exact: a ray from the point towards the sun against the heightfield.
    Exact,
}

/// Linear radiance per pixel, row-major RGB. units: W m^-2 sr^-1 nm^-1
pub struct ReferenceImage {
    pub width: u32,
    pub height: u32,
    pub radiance: Vec<DVec3>,
}

impl ReferenceImage {
    /// The exposure the scene's mode gives this image (twin of the exposure pass).
    pub fn exposure(&self, frame: &FrameSetup) -> ExposureReading {
        resolve_exposure(frame.exposure, log_average_luminance(self.radiance.iter().map(|p| p.to_array())))
    }

    /// sRGB RGBA8 with the scene's exposure and tone curve (twin of the
    /// exposure and tone-map passes).
    pub fn to_ldr(&self, frame: &FrameSetup) -> Vec<u8> {
        let exposure = self.exposure(frame).exposure;
        self.radiance
            .iter()
            .flat_map(|p| {
                let d = display_encode(p.to_array(), exposure, frame.tonemap);
                [d[0], d[1], d[2], 1.0].map(|c| (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
            })
            .collect()
    }
}

/// World-space visibility of the sun from camera-relative point p.
fn sun_visibility(visibility: &Visibility<'_>, frame: &FrameSetup, hf: &Heightfield, p: DVec3) -> f64 {
    match visibility {
        Visibility::ShadowMap(map) => shadow_map_visibility(map, frame, p),
        Visibility::Exact => {
            let world = p + frame.camera_position;
            // Start a metre off the surface so a surface point does not hit itself.
            match hf.intersect_ray(world, frame.sun_direction, 1.0, f64::INFINITY) {
                Some(_) => 0.0,
                None => 1.0,
            }
        }
    }
}

/// Renders `scene` as the GPU brute pass would, with `steps` ray-march steps.
pub fn render(
    scene: &Scene,
    frame: &FrameSetup,
    hf: &Heightfield,
    lut: &dyn SunTransmittance,
    visibility: &Visibility<'_>,
    steps: u32,
) -> ReferenceImage {
    let atm = &scene.atmosphere;
    let (w, h) = (frame.width, frame.height);
    let media = super::media::MediaFrame::new(
        &crate::world::media::Media::new(&scene.fog, &scene.lights),
        frame.camera_position,
        (frame.planet_center.length() - atm.bottom_radius_m, atm.bottom_radius_m),
        scene.quality.media_shadow_steps,
        frame.sun_direction,
    );
    let radiance: Vec<DVec3> = (0..w * h)
        .into_par_iter()
        .map(|index| {
            let pixel = DVec2::new((index % w) as f64 + 0.5, (index / w) as f64 + 0.5);
            let dir = frame.camera_ray_direction(pixel);
            let seg = get_ray_segment(atm, frame.planet_center, DVec3::ZERO, dir);
            // The scene pass: terrain first, then the planet's sphere.
            let terrain_t = hf.intersect_ray(frame.camera_position, dir, crate::world::CAMERA_NEAR_M, f64::INFINITY);
            let surface = match terrain_t {
                Some(t) => {
                    let p = dir * t;
                    let world = p + frame.camera_position;
                    let (_, n) = hf.surface_at(world.x, world.y).expect("hit lies on the tile");
                    Some((t, p, n))
                }
                None if seg.hits_ground => {
                    let p = dir * seg.t_end;
                    Some((seg.t_end, p, (p - frame.planet_center).normalize()))
                }
                None => None,
            };
            let (t_end, scene_color) = match surface {
                Some((t, p, n)) => {
                    let v = sun_visibility(visibility, frame, hf, p + n * frame.shadow_normal_offset);
                    (t, shade_surface(atm, lut, frame.planet_center, frame.sun_direction, p, n, v))
                }
                None => (seg.t_end, sun_disk_radiance(atm, dir.dot(frame.sun_direction))),
            };
            let visible = |p: DVec3| sun_visibility(visibility, frame, hf, p);
            let s = if media.is_present() {
                super::media_scattering::integrate_media_scattering(
                    atm,
                    lut,
                    &media,
                    frame.planet_center,
                    frame.sun_direction,
                    DVec3::ZERO,
                    dir,
                    seg.t_start,
                    t_end,
                    steps,
                    crate::constants::MEDIA_AIR | crate::constants::MEDIA_AMBIENT,
                    &visible,
                )
            } else {
                integrate_single_scattering(
                    atm,
                    lut,
                    frame.planet_center,
                    frame.sun_direction,
                    DVec3::ZERO,
                    dir,
                    seg.t_start,
                    t_end,
                    steps,
                    &visible,
                )
            };
            scene_color * s.transmittance + s.inscatter
        })
        .collect();
    ReferenceImage { width: w, height: h, radiance }
}

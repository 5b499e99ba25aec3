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

/// A pixel's ray as the scene pass sees it: its direction, the stretch of it
/// in the atmosphere up to the surface, and the surface's colour (or the
/// sun's disk) behind it.
pub struct PixelSurface {
    pub dir: DVec3,
    pub t_start: f64,
    pub t_end: f64,
    pub color: DVec3,
}

/// The scene pass on the CPU for the ray through `pixel` (its centre in
/// pixel units): terrain first, then the planet's sphere; the surface
/// shaded with the shadow map's (or the exact) sun visibility.
pub fn pixel_surface(
    scene: &Scene,
    frame: &FrameSetup,
    hf: &Heightfield,
    lut: &dyn SunTransmittance,
    visibility: &Visibility<'_>,
    pixel: DVec2,
) -> PixelSurface {
    let atm = &scene.atmosphere;
    let dir = frame.camera_ray_direction(pixel);
    let seg = get_ray_segment(atm, frame.planet_center, DVec3::ZERO, dir);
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
    let (t_end, color) = match surface {
        Some((t, p, n)) => {
            let v = sun_visibility(visibility, frame, hf, p + n * frame.shadow_normal_offset);
            (t, shade_surface(atm, lut, frame.planet_center, frame.sun_direction, p, n, v))
        }
        None => (seg.t_end, sun_disk_radiance(atm, dir.dot(frame.sun_direction))),
    };
    PixelSurface { dir, t_start: seg.t_start, t_end, color }
}

/// The media of `scene` in the frame's coordinates, as brute force marches them.
pub fn media_frame(scene: &Scene, frame: &FrameSetup) -> super::media::MediaFrame {
    let atm = &scene.atmosphere;
    super::media::MediaFrame::new(
        &crate::world::media::Media::new(&scene.fog, &scene.lights),
        frame.camera_position,
        (frame.planet_center.length() - atm.bottom_radius_m, atm.bottom_radius_m),
        scene.quality.media_shadow_steps,
        frame.sun_direction,
    )
}

/// Brute force's march along a pixel's ray (the air, and the media where
/// the frame has them), with `visible` the sun's visibility at a point.
#[allow(clippy::too_many_arguments)]
pub fn march_pixel(
    scene: &Scene,
    frame: &FrameSetup,
    media: &super::media::MediaFrame,
    lut: &dyn SunTransmittance,
    ray: &PixelSurface,
    steps: u32,
    visible: &dyn Fn(DVec3) -> f64,
) -> super::single_scattering::Scattering {
    let atm = &scene.atmosphere;
    if media.is_present() {
        super::media_scattering::integrate_media_scattering(
            atm,
            lut,
            media,
            frame.planet_center,
            frame.sun_direction,
            DVec3::ZERO,
            ray.dir,
            ray.t_start,
            ray.t_end,
            steps,
            crate::constants::MEDIA_AIR | crate::constants::MEDIA_AMBIENT,
            visible,
        )
    } else {
        integrate_single_scattering(
            atm,
            lut,
            frame.planet_center,
            frame.sun_direction,
            DVec3::ZERO,
            ray.dir,
            ray.t_start,
            ray.t_end,
            steps,
            visible,
        )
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
    let (w, h) = (frame.width, frame.height);
    let media = media_frame(scene, frame);
    let radiance: Vec<DVec3> = (0..w * h)
        .into_par_iter()
        .map(|index| {
            let pixel = DVec2::new((index % w) as f64 + 0.5, (index / w) as f64 + 0.5);
            let ray = pixel_surface(scene, frame, hf, lut, visibility, pixel);
            let visible = |p: DVec3| sun_visibility(visibility, frame, hf, p);
            let s = march_pixel(scene, frame, &media, lut, &ray, steps, &visible);
            ray.color * s.transmittance + s.inscatter
        })
        .collect();
    ReferenceImage { width: w, height: h, radiance }
}

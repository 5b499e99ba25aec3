//! The ali2016 baseline on the CPU, twin of baselines::ali and its shaders:
//! brute force's march at the centre of each subsample x subsample block
//! with soft shadows (common::soft_shadow), then the joint bilateral
//! upsampling guided by the rays' lengths (ali_upsample.wgsl), then the
//! composite of the surface behind it.

use super::atmosphere::SunTransmittance;
use super::multiple_scattering::AtmosphereTables;
use super::ray::get_far_ray_transmittance;
use super::render::{march_pixel, media_frame, pixel_surface, ReferenceImage, Visibility};
use super::shadow::{soft_shadow_visibility, ShadowMapData};
use crate::constants::{ALI_BILATERAL_SIGMA, ALI_MIN_TOTAL_WEIGHT};
use crate::params::Scene;
use crate::world::{FrameSetup, Heightfield};
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// One low-resolution texel: its ray's in-scattering and transmittance, and
/// the ray's length in the atmosphere (the upsampling's guide).
#[derive(Clone, Copy)]
struct LowTexel {
    inscatter: DVec3,
    transmittance: DVec3,
    length: f64,
}

/// The full-resolution pixel whose ray low-resolution texel (x, y) marches:
/// the centre of its block, clamped to the image. Twin: WGSL ali_block_centre.
fn block_centre(x: u32, y: u32, subsample: u32, width: u32, height: u32) -> (u32, u32) {
    ((x * subsample + subsample / 2).min(width - 1), (y * subsample + subsample / 2).min(height - 1))
}

/// Renders `scene` as the GPU's ali2016 method does (quality.subsample and
/// `steps`), with the GPU's shadow map: soft shadows in the march, the
/// 2x2 PCF on the surfaces (the scene pass).
pub fn render_ali(
    scene: &Scene,
    frame: &FrameSetup,
    hf: &Heightfield,
    tables: &AtmosphereTables,
    shadow_map: &ShadowMapData<'_>,
    steps: u32,
) -> ReferenceImage {
    let (w, h, sub) = (frame.width, frame.height, scene.quality.subsample);
    // The low-resolution grid (twin of baselines::ali::low_resolution).
    let (lw, lh) = (w.div_ceil(sub), h.div_ceil(sub));
    let lut: &dyn SunTransmittance = tables;
    let media = media_frame(scene, frame);
    let surfaces = Visibility::ShadowMap(*shadow_map);
    let soft = |p: DVec3| soft_shadow_visibility(shadow_map, frame, p);
    let low: Vec<LowTexel> = (0..lw * lh)
        .into_par_iter()
        .map(|i| {
            let (x, y) = block_centre(i % lw, i / lw, sub, w, h);
            let ray = pixel_surface(scene, frame, hf, lut, &surfaces, DVec2::new(x as f64 + 0.5, y as f64 + 0.5));
            let s = march_pixel(scene, frame, &media, lut, &ray, steps, &soft);
            LowTexel {
                inscatter: s.inscatter,
                transmittance: s.transmittance,
                length: (ray.t_end - ray.t_start).max(0.0),
            }
        })
        .collect();
    let radiance = (0..w * h)
        .into_par_iter()
        .map(|index| {
            let (px, py) = (index % w, index / w);
            let ray = pixel_surface(scene, frame, hf, lut, &surfaces, DVec2::new(px as f64 + 0.5, py as f64 + 0.5));
            let length = (ray.t_end - ray.t_start).max(0.0);
            let u = (DVec2::new(px as f64, py as f64) - (sub / 2) as f64) / sub as f64;
            let u0 = u.floor();
            let w1 = u - u0;
            let (mut l, mut t_low, mut total) = (DVec3::ZERO, DVec3::ZERO, 0.0);
            let (mut nearest, mut nearest_ratio) = (None, f64::MAX);
            for j in 0..4 {
                let (ox, oy) = (j & 1, j >> 1);
                let tx = (u0.x as i64 + ox).clamp(0, lw as i64 - 1) as u32;
                let ty = (u0.y as i64 + oy).clamp(0, lh as i64 - 1) as u32;
                let bilinear = if ox == 1 { w1.x } else { 1.0 - w1.x } * if oy == 1 { w1.y } else { 1.0 - w1.y };
                let s = low[(ty * lw + tx) as usize];
                let ratio = (s.length.max(1e-3) / length.max(1e-3)).ln().abs();
                let weight = bilinear * (-(ratio * ratio) / (ALI_BILATERAL_SIGMA * ALI_BILATERAL_SIGMA)).exp();
                l += weight * s.inscatter;
                t_low += weight * s.transmittance;
                total += weight;
                if ratio < nearest_ratio {
                    (nearest, nearest_ratio) = (Some(s), ratio);
                }
            }
            let nearest = nearest.expect("four texels");
            let weighted = total > ALI_MIN_TOTAL_WEIGHT;
            let inscatter = if weighted { l / total } else { nearest.inscatter };
            // Without media the pixel's own transmittance from the table
            // (shadows do not change it); through media the march's, upsampled.
            let transmittance = if !media.is_present() {
                let atm = &scene.atmosphere;
                get_far_ray_transmittance(
                    atm,
                    &tables.optical_depth,
                    frame.planet_center,
                    ray.dir,
                    ray.t_start,
                    ray.t_end,
                )
            } else if weighted {
                t_low / total
            } else {
                nearest.transmittance
            };
            ray.color * transmittance + inscatter
        })
        .collect();
    ReferenceImage { width: w, height: h, radiance }
}

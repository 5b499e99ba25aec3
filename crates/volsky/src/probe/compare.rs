//! `volsky probe`'s comparisons: one quantity from the GPU's shared WGSL
//! functions and tables beside its f64 CPU twin, in the three channels.
//! The CLI checks the flags' ranges and prints these.

use super::Probe;
use crate::error::Result;
use crate::gpu::Context;
use crate::params::Atmosphere;
use crate::reference::atmosphere::{
    compute_optical_depth_to_top_atmosphere_boundary, transmittance_from_optical_depth, ExactTransmittance,
    SunTransmittance,
};
use crate::reference::multiple_scattering::AtmosphereTables;
use crate::reference::single_scattering::integrate_sky_ray;
use glam::DVec3;

/// One quantity, GPU beside CPU, per channel (680/550/440 nm).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Comparison {
    pub gpu: [f64; 3],
    pub cpu: [f64; 3],
}

/// Transmittance to the top of the atmosphere from `altitude_m` along
/// `mu` (cos of the view zenith): the table's lookup against 20 000
/// trapezoids of direct integration.
pub fn transmittance(ctx: &Context, atm: &Atmosphere, altitude_m: f64, mu: f64) -> Result<Comparison> {
    let probe = Probe::new(ctx, atm)?;
    let r = atm.bottom_radius_m + altitude_m;
    let out = probe.functions(&[[r as f32, mu as f32, 1.0, 1.0]])?[0];
    let column = compute_optical_depth_to_top_atmosphere_boundary(atm, r, mu, 20_000);
    Ok(Comparison {
        gpu: out.transmittance_to_top.map(|v| v as f64),
        cpu: transmittance_from_optical_depth(atm, column).to_array(),
    })
}

/// Where a sky probe looks from. Angles in degrees; the sun lies in the
/// plane of azimuth 0.
#[derive(Debug, Clone, Copy)]
pub struct SkyRay {
    pub altitude_m: f64,
    pub sun_zenith_deg: f64,
    pub view_zenith_deg: f64,
    pub view_azimuth_deg: f64,
    pub steps: u32,
}

/// Sky radiance (W m^-2 sr^-1 nm^-1) along one ray, marched in `steps`
/// steps on both sides. With single scattering only (`atm.multiple_scattering`
/// off) the CPU side integrates the sun's transmittance directly; with
/// multiple scattering it uses the CPU twins of all three tables.
pub fn sky(ctx: &Context, atm: &Atmosphere, ray: SkyRay) -> Result<Comparison> {
    let probe = Probe::new(ctx, atm)?;
    let (vz, va, sz) =
        (ray.view_zenith_deg.to_radians(), ray.view_azimuth_deg.to_radians(), ray.sun_zenith_deg.to_radians());
    let gpu = probe.sky(&[[ray.altitude_m as f32, vz as f32, va as f32, sz as f32]], ray.steps)?[0].map(|v| v as f64);
    let planet_center = DVec3::new(0.0, 0.0, -(atm.bottom_radius_m + ray.altitude_m));
    let dir = DVec3::new(vz.sin() * va.sin(), vz.sin() * va.cos(), vz.cos());
    let sun = DVec3::new(0.0, sz.sin(), sz.cos());
    let exact = ExactTransmittance { steps: 1000 };
    let tables;
    let lut: &dyn SunTransmittance = if atm.multiple_scattering {
        tables = AtmosphereTables::build(atm);
        &tables
    } else {
        &exact
    };
    let cpu = integrate_sky_ray(atm, lut, planet_center, sun, dir, ray.steps).inscatter.to_array();
    Ok(Comparison { gpu, cpu })
}

/// Horizontal irradiance at the ground of `altitude_m` (W m^-2 nm^-1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Irradiance {
    /// The sun's, through the transmittance table.
    pub direct: Comparison,
    /// The sky's, from the sky irradiance table.
    pub sky: Comparison,
}

/// Irradiance from the GPU's tables, read back and looked up by the CPU twin
/// of the lookup, against the tables that the CPU twins of the passes build.
pub fn irradiance(ctx: &Context, atm: &Atmosphere, altitude_m: f64, sun_zenith_deg: f64) -> Result<Irradiance> {
    let probe = Probe::new(ctx, atm)?;
    let (ms, sky_irradiance) = probe.sky_luts().read(ctx)?;
    let gpu = AtmosphereTables::from_gpu(&probe.lut().build_and_read(ctx, &atm.into())?, &ms, &sky_irradiance);
    let cpu = AtmosphereTables::build(atm);
    let (r, mu_s) = (atm.bottom_radius_m + altitude_m, sun_zenith_deg.to_radians().cos());
    let direct = |t: &AtmosphereTables| {
        (DVec3::from_array(atm.solar_irradiance) * t.get_transmittance_to_sun(atm, r, mu_s) * mu_s.max(0.0)).to_array()
    };
    let sky = |t: &AtmosphereTables| t.get_sky_irradiance(atm, r, mu_s).to_array();
    Ok(Irradiance {
        direct: Comparison { gpu: direct(&gpu), cpu: direct(&cpu) },
        sky: Comparison { gpu: sky(&gpu), cpu: sky(&cpu) },
    })
}

/// `probe media`'s segment: the fog and lights of a scene between two
/// world points.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MediaComparison {
    /// Transmittance from `from` to `to`. units: 1
    pub transmittance: Comparison,
    /// Radiance arriving at `from` from the direction of `to`, scattered
    /// along the segment: single scattering of the sun and of every local
    /// light, with the fog's self-shadowing and the fog between each light
    /// and each point, and no ambient (no multiple scattering, no sky
    /// light), the sun unshadowed by terrain. units: W m^-2 sr^-1 nm^-1
    pub in_scattering: Comparison,
}

/// The scene's media between world points `from` and `to`, `steps`
/// midpoint steps on both sides; `air` false leaves out the atmosphere.
/// The CPU side builds its own tables.
pub fn media(
    ctx: &Context,
    scene: &crate::params::Scene,
    from: DVec3,
    to: DVec3,
    air: bool,
    steps: u32,
) -> Result<MediaComparison> {
    use crate::reference::media::MediaFrame;
    use crate::reference::media_scattering::integrate_media_scattering;
    let atm = &scene.atmosphere;
    let probe = Probe::new(ctx, atm)?;
    let planet_center = DVec3::new(0.0, 0.0, -atm.bottom_radius_m) - from;
    let altitude = planet_center.length() - atm.bottom_radius_m;
    let media = crate::world::media::Media::new(&scene.fog, &scene.lights);
    let sun = crate::world::sun_direction(scene.sun.elevation_deg, scene.sun.azimuth_deg);
    let mut frame =
        MediaFrame::new(&media, from, (altitude, atm.bottom_radius_m), scene.quality.media_shadow_steps, sun);
    // The probe has no terrain: it shadows neither the sun nor the spots
    // (its atlas is an empty placeholder).
    for light in &mut frame.lights {
        light.shadow_tile = None;
    }
    let flags = if air { crate::constants::MEDIA_AIR } else { 0 };
    let gpu = probe.media_segments(&frame, planet_center, sun, &[(DVec3::ZERO, to - from)], steps, flags)?[0];
    let tables = AtmosphereTables::build(atm);
    let d = (to - from).length();
    let cpu = integrate_media_scattering(
        atm,
        &tables,
        &frame,
        planet_center,
        sun,
        DVec3::ZERO,
        (to - from) / d,
        0.0,
        d,
        steps,
        flags,
        &|_| 1.0,
    );
    let f = |v: [f32; 3]| v.map(|x| x as f64);
    Ok(MediaComparison {
        transmittance: Comparison { gpu: f(gpu.transmittance), cpu: cpu.transmittance.to_array() },
        in_scattering: Comparison { gpu: f(gpu.inscatter), cpu: cpu.inscatter.to_array() },
    })
}

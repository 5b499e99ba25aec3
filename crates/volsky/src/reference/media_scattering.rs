//! Twin of shaders/common/media_scattering.wgsl: local lights, and brute
//! force's march through the atmosphere with fog, in f64.

use super::atmosphere::*;
use super::media::*;
use super::multiple_scattering::multiple_scattering_in_scattering;
use super::single_scattering::{segment_integral, Scattering};
use crate::constants::{LIGHT_MIN_DISTANCE_M, MEDIA_AIR, MEDIA_AMBIENT};
use crate::params::Atmosphere;
use glam::DVec3;

/// Twin of WGSL LightArrival.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightArrival {
    /// units: W m^-2 nm^-1
    pub irradiance: DVec3,
    pub to_light: DVec3,
    /// units: m
    pub distance: f64,
}

pub fn local_light_arrival(light: &LocalLight, p: DVec3) -> LightArrival {
    let v = light.position - p;
    let d2 = v.length_squared();
    let mut arrival = LightArrival { irradiance: DVec3::ZERO, to_light: DVec3::Z, distance: 0.0 };
    if d2 >= light.range * light.range {
        return arrival;
    }
    let d = d2.sqrt();
    arrival.distance = d;
    arrival.to_light = if d > 0.0 { v / d } else { DVec3::Z };
    let x = d2 / (light.range * light.range);
    let window = (1.0 - x * x) * (1.0 - x * x);
    let spot = spot_cone(light, -arrival.to_light);
    arrival.irradiance =
        light.radiant_intensity * (spot * window / d2.max(LIGHT_MIN_DISTANCE_M * LIGHT_MIN_DISTANCE_M));
    arrival
}

/// Twin of WGSL light_falloff_smooth: the inverse square's smooth part at
/// squared distance d2 for halo radius r. units: m^-2
pub fn light_falloff_smooth(d2: f64, r: f64) -> f64 {
    let r2 = r * r;
    if d2 >= r2 {
        return 1.0 / d2.max(LIGHT_MIN_DISTANCE_M * LIGHT_MIN_DISTANCE_M);
    }
    (2.0 - d2 / r2) / r2
}

/// Twin of WGSL light_falloff_halo: the rest, 0 from r on. units: m^-2
pub fn light_falloff_halo(d2: f64, r: f64) -> f64 {
    if d2 >= r * r {
        return 0.0;
    }
    (1.0 / d2.max(LIGHT_MIN_DISTANCE_M * LIGHT_MIN_DISTANCE_M) - light_falloff_smooth(d2, r)).max(0.0)
}

/// Twin of WGSL local_light_in_scattering (for halo radius 0).
#[allow(clippy::too_many_arguments)]
pub fn local_light_in_scattering(
    atm: &Atmosphere,
    media: &MediaFrame,
    planet_center: DVec3,
    p: DVec3,
    dir: DVec3,
    densities: DVec3,
    fog: FogSample,
    air: bool,
    steps: u32,
    light: &LocalLight,
) -> DVec3 {
    let a = local_light_arrival(light, p);
    if a.irradiance == DVec3::ZERO {
        return DVec3::ZERO;
    }
    let (sigma_air, sigma_r, sigma_m) = if air {
        (
            get_extinction(atm, densities),
            rgb(atm.rayleigh_scattering) * densities.x,
            rgb(atm.mie_scattering) * densities.y,
        )
    } else {
        (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO)
    };
    let fog_depth = fog_optical_depth(media, planet_center, p, a.to_light, a.distance, steps);
    let e = -(sigma_air * a.distance + DVec3::splat(fog_depth));
    let transmittance = DVec3::new(e.x.exp(), e.y.exp(), e.z.exp());
    let nu = dir.dot(a.to_light);
    let scattering = sigma_r * rayleigh_phase_function(nu)
        + sigma_m * mie_phase_function(atm.mie_g, nu)
        + DVec3::splat(fog.sigma_s * fog_phase(fog, nu));
    a.irradiance * transmittance * scattering
}

/// Twin of WGSL MediaSource.
#[derive(Debug, Clone, Copy)]
pub struct MediaSource {
    pub j: DVec3,
    pub sigma_t: DVec3,
    pub densities: DVec3,
    pub fog: FogSample,
}

/// Twin of WGSL media_phase.
pub fn media_phase(atm: &Atmosphere, dir: DVec3, sun_direction: DVec3) -> DVec3 {
    let nu = dir.dot(sun_direction);
    DVec3::new(rayleigh_phase_function(nu), mie_phase_function(atm.mie_g, nu), nu)
}

/// Twin of WGSL get_media_source; `light_visibility` is the entry file's
/// visibility function. The CPU has no shadow volume: with
/// MEDIA_SHADOW_VOLUME it marches what the volume holds (the clusters' and
/// volumes' depth towards the sun, fog_optical_depth), as without.
#[allow(clippy::too_many_arguments)]
pub fn get_media_source(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    media: &MediaFrame,
    planet_center: DVec3,
    sun_direction: DVec3,
    p: DVec3,
    dir: DVec3,
    phase: DVec3,
    flags: u32,
    light_visibility: &dyn Fn(DVec3) -> f64,
) -> MediaSource {
    let air = flags & MEDIA_AIR != 0;
    let to_p = p - planet_center;
    let r = to_p.length();
    let mu_s = to_p.dot(sun_direction) / r;
    let densities = if air { get_layer_densities(atm, r - atm.bottom_radius_m) } else { DVec3::ZERO };
    let fog = get_fog(media, p, get_fog_altitude(&media.height_fog, planet_center, p));
    let sigma_t = get_extinction(atm, densities) + DVec3::splat(fog.sigma_t);
    let sun_scattering = rgb(atm.rayleigh_scattering) * densities.x * phase.x
        + rgb(atm.mie_scattering) * densities.y * phase.y
        + DVec3::splat(fog.sigma_s * fog_phase(fog, phase.z));
    let mut j = DVec3::ZERO;
    if sun_scattering.cmpgt(DVec3::ZERO).any() {
        let has_fog = media.height_fog.density > 0.0 || !media.clusters.is_empty() || !media.volumes.is_empty();
        let fog_depth = if has_fog {
            fog_optical_depth(media, planet_center, p, sun_direction, -1.0, media.shadow_steps)
        } else {
            0.0
        };
        let t_sun = if air { lut.get_transmittance_to_sun(atm, r, mu_s) } else { DVec3::ONE };
        j = rgb(atm.solar_irradiance) * t_sun * sun_scattering * (light_visibility(p) * (-fog_depth).exp());
    }
    if flags & MEDIA_AMBIENT != 0 {
        j += multiple_scattering_in_scattering(atm, lut, to_p, densities, sun_direction, dir);
        if fog.sigma_s > 0.0 {
            j += fog.sigma_s * lut.get_sky_irradiance(atm, r, mu_s) / (2.0 * std::f64::consts::PI);
        }
    }
    MediaSource { j, sigma_t, densities, fog }
}

/// Twin of WGSL integrate_media_scattering over all its steps from L 0
/// and T 1; `light_visibility` is the entry file's visibility function.
#[allow(clippy::too_many_arguments)]
pub fn integrate_media_scattering(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    media: &MediaFrame,
    planet_center: DVec3,
    sun_direction: DVec3,
    origin: DVec3,
    dir: DVec3,
    t_start: f64,
    t_end: f64,
    steps: u32,
    flags: u32,
    light_visibility: &dyn Fn(DVec3) -> f64,
) -> Scattering {
    let start = Scattering { inscatter: DVec3::ZERO, transmittance: DVec3::ONE };
    integrate_media_scattering_steps(
        atm,
        lut,
        media,
        planet_center,
        sun_direction,
        origin,
        dir,
        (t_start, t_end),
        (steps, 0, steps),
        flags,
        start,
        light_visibility,
    )
}

/// Twin of WGSL integrate_media_scattering with its chunk: `range` is
/// (t_start, t_end), `chunk` (steps, first, end), and the march continues
/// from `state`.
#[allow(clippy::too_many_arguments)]
pub fn integrate_media_scattering_steps(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    media: &MediaFrame,
    planet_center: DVec3,
    sun_direction: DVec3,
    origin: DVec3,
    dir: DVec3,
    (t_start, t_end): (f64, f64),
    (steps, first, end): (u32, u32, u32),
    flags: u32,
    state: Scattering,
    light_visibility: &dyn Fn(DVec3) -> f64,
) -> Scattering {
    let mut result = state;
    if t_end <= t_start {
        return result;
    }
    let air = flags & MEDIA_AIR != 0;
    let phase = media_phase(atm, dir, sun_direction);
    let dt = (t_end - t_start) / steps as f64;
    for i in first..end {
        let p = origin + dir * (t_start + (i as f64 + 0.5) * dt);
        let m = get_media_source(atm, lut, media, planet_center, sun_direction, p, dir, phase, flags, light_visibility);
        let mut j = m.j;
        for light in &media.lights {
            j += local_light_in_scattering(
                atm,
                media,
                planet_center,
                p,
                dir,
                m.densities,
                m.fog,
                air,
                media.shadow_steps,
                light,
            );
        }
        result.inscatter += result.transmittance * j * segment_integral(m.sigma_t, dt);
        let e = -m.sigma_t * dt;
        result.transmittance *= DVec3::new(e.x.exp(), e.y.exp(), e.z.exp());
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The halo split: the two parts sum to the whole inverse square, both
    /// are non-negative, the smooth part meets 1/d^2 at the radius with its
    /// value and slope, and the halo is 0 from the radius on.
    #[test]
    fn the_inverse_square_splits_into_a_smooth_part_and_a_halo() {
        let m2 = LIGHT_MIN_DISTANCE_M * LIGHT_MIN_DISTANCE_M;
        for r in [crate::constants::HALO_MIN_RADIUS_M, 7.0, 250.0] {
            for k in 0..=400 {
                let d = 2.0 * r * k as f64 / 400.0;
                let d2 = d * d;
                let (s, h) = (light_falloff_smooth(d2, r), light_falloff_halo(d2, r));
                assert!(s >= 0.0 && h >= 0.0, "r {r} d {d}: {s} {h}");
                assert!((s + h - 1.0 / d2.max(m2)).abs() <= 1e-12 / d2.max(m2), "r {r} d {d}");
                assert!(s <= 2.0 / (r * r) * (1.0 + 1e-12));
                if d >= r {
                    assert_eq!(h, 0.0);
                }
            }
            let e = 1e-6 * r;
            let slope = |f: &dyn Fn(f64) -> f64, d: f64| (f(d + e) - f(d - e)) / (2.0 * e);
            let smooth = |d: f64| light_falloff_smooth(d * d, r);
            assert!((smooth(r - e) - smooth(r + e)).abs() < 1e-5 / (r * r));
            assert!((slope(&smooth, r - 2.0 * e) - slope(&smooth, r + 2.0 * e)).abs() < 1e-3 * 2.0 / (r * r * r));
        }
        // Radius 0 (brute force): everything is the smooth part.
        assert_eq!(light_falloff_smooth(4.0, 0.0), 0.25);
        assert_eq!(light_falloff_halo(4.0, 0.0), 0.0);
    }
}

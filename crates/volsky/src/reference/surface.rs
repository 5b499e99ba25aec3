//! Twins of shaders/common/surface.wgsl.

use super::atmosphere::*;
use super::math::*;
use crate::params::Atmosphere;
use glam::DVec3;

fn mix3(a: DVec3, b: DVec3, t: f64) -> DVec3 {
    a + (b - a) * t
}

pub fn terrain_albedo(h: f64, slope_cos: f64) -> DVec3 {
    let grass = DVec3::new(0.09, 0.12, 0.05);
    let rock = DVec3::new(0.22, 0.20, 0.18);
    let snow = DVec3::new(0.75, 0.77, 0.80);
    let rockiness = 1.0 - smoothstep(0.78, 0.92, slope_cos);
    let snowline = 1900.0 + 600.0 * (1.0 - slope_cos);
    let snowiness = smoothstep(snowline - 150.0, snowline + 150.0, h) * smoothstep(0.55, 0.75, slope_cos);
    mix3(mix3(grass, rock, rockiness), snow, snowiness)
}

pub fn shade_surface(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    planet_center: DVec3,
    sun_direction: DVec3,
    p: DVec3,
    n: DVec3,
    sun_visibility: f64,
) -> DVec3 {
    let to_p = p - planet_center;
    let r = to_p.length();
    let up = to_p / r;
    let mu_s = up.dot(sun_direction);
    let albedo = terrain_albedo(r - atm.bottom_radius_m, n.dot(up));
    let direct = rgb(atm.solar_irradiance)
        * lut.get_transmittance_to_sun(atm, r, mu_s)
        * (sun_visibility * n.dot(sun_direction).max(0.0));
    let sky = lut.get_sky_irradiance(atm, r, mu_s) * (0.5 + 0.5 * n.dot(up));
    albedo / PI * (direct + sky)
}

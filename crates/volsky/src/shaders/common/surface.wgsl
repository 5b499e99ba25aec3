// Terrain and ground shading. Twin: reference::surface.

#import common::types
#import common::math
#import common::atmosphere
#import common::multiple_scattering

// Albedo from altitude (m) and slope (cos of the angle between the surface
// normal and the local vertical): vegetation on gentle slopes, rock on steep
// ones, snow above a line that rises on steep faces.
fn terrain_albedo(h: f32, slope_cos: f32) -> vec3<f32> {
    let grass = vec3<f32>(0.09, 0.12, 0.05);
    let rock = vec3<f32>(0.22, 0.20, 0.18);
    let snow = vec3<f32>(0.75, 0.77, 0.80);
    let rockiness = 1.0 - smoothstep(0.78, 0.92, slope_cos);
    let snowline = 1900.0 + 600.0 * (1.0 - slope_cos);
    let snowiness = smoothstep(snowline - 150.0, snowline + 150.0, h) * smoothstep(0.55, 0.75, slope_cos);
    return mix(mix(grass, rock, rockiness), snow, snowiness);
}

// Radiance leaving a Lambertian surface at camera-relative p with unit normal
// n, lit by the sun (visibility in [0, 1]) and the sky: the sky irradiance
// table's value on a horizontal surface, scaled by the fraction of the sky
// that a tilted surface sees, (1 + n . up) / 2. W m^-2 sr^-1 nm^-1
fn shade_surface(
    atm: AtmosphereParams,
    lut: texture_2d<f32>,
    irradiance_lut: texture_2d<f32>,
    planet_center: vec3<f32>,
    sun_direction: vec3<f32>,
    p: vec3<f32>,
    n: vec3<f32>,
    sun_visibility: f32,
) -> vec3<f32> {
    let to_p = p - planet_center;
    let r = length(to_p);
    let up = to_p / r;
    let mu_s = dot(up, sun_direction);
    let albedo = terrain_albedo(r - atm.bottom_radius, dot(n, up));
    let direct = atm.solar_irradiance * get_transmittance_to_sun(atm, lut, r, mu_s)
        * (sun_visibility * max(dot(n, sun_direction), 0.0));
    let sky = get_sky_irradiance(atm, irradiance_lut, r, mu_s) * (0.5 + 0.5 * dot(n, up));
    return albedo / PI * (direct + sky);
}

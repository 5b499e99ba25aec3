// Multiple scattering after Hillaire 2020 ("A scalable and production ready
// sky and atmosphere rendering technique", section 5.5), and the sky's
// irradiance on the ground. Two small tables over (cos sun zenith mu_s,
// radius r), built when the atmosphere changes (atmosphere::SkyLuts):
// - multiple_scattering_lut: Psi_ms, the radiance that light scattered twice
//   or more adds per unit scattering coefficient, isotropic and unshadowed,
//   with infinite orders summed as the geometric series L_2 / (1 - f_ms),
//   per unit solar irradiance;
// - sky_irradiance_lut: the irradiance on a horizontal surface from the sky
//   hemisphere, single plus multiple scattering, W m^-2 nm^-1.
// Twins: reference::multiple_scattering.
//
// Depends on: types, math, atmosphere.

// Texture coordinates of (r, mu_s) in a table of `size` texels: mu_s and the
// altitude both linear (Hillaire 2020), texel centres at the ends.
fn sky_lut_uv(atm: AtmosphereParams, r: f32, mu_s: f32, size: vec2<u32>) -> vec2<f32> {
    let x_mu_s = clamp(0.5 + 0.5 * mu_s, 0.0, 1.0);
    let x_r = clamp((r - atm.bottom_radius) / (atm.top_radius - atm.bottom_radius), 0.0, 1.0);
    return vec2<f32>(get_texture_coord_from_unit_range(x_mu_s, size.x), get_texture_coord_from_unit_range(x_r, size.y));
}

// Inverse of sky_lut_uv: (r, mu_s) at a texture coordinate.
fn get_r_mu_s_from_sky_lut_uv(atm: AtmosphereParams, uv: vec2<f32>, size: vec2<u32>) -> vec2<f32> {
    let x_mu_s = get_unit_range_from_texture_coord(uv.x, size.x);
    let x_r = get_unit_range_from_texture_coord(uv.y, size.y);
    return vec2<f32>(atm.bottom_radius + x_r * (atm.top_radius - atm.bottom_radius), clamp_cosine(2.0 * x_mu_s - 1.0));
}

fn multiple_scattering_lut_size() -> vec2<u32> {
    return vec2<u32>(MULTIPLE_SCATTERING_LUT_WIDTH, MULTIPLE_SCATTERING_LUT_HEIGHT);
}

fn sky_irradiance_lut_size() -> vec2<u32> {
    return vec2<u32>(SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_LUT_HEIGHT);
}

// Sunlight scattered twice or more towards any direction at (r, mu_s), per
// unit scattering coefficient: E_sun Psi_ms, W m^-2 sr^-1 nm^-1 per m^-1.
// Zero when the atmosphere has multiple scattering off.
fn get_multiple_scattering(atm: AtmosphereParams, lut: texture_2d<f32>, r: f32, mu_s: f32) -> vec3<f32> {
    let size = multiple_scattering_lut_size();
    return atm.solar_irradiance * lut_bilinear(lut, sky_lut_uv(atm, r, mu_s, size), size) * atm.multiple_scattering;
}

// The multiple-scattering source per metre at a point (offset to_p from the
// planet centre, layer densities given): sigma_s E_sun Psi_ms. It is added at
// every step of a march, unshadowed. W m^-2 sr^-1 nm^-1 per m
fn multiple_scattering_in_scattering(
    atm: AtmosphereParams,
    lut: texture_2d<f32>,
    to_p: vec3<f32>,
    densities: vec3<f32>,
    sun_direction: vec3<f32>,
) -> vec3<f32> {
    let r = length(to_p);
    let sigma_s = atm.rayleigh_scattering * densities.x + atm.mie_scattering * densities.y;
    return sigma_s * get_multiple_scattering(atm, lut, r, dot(to_p, sun_direction) / r);
}

// Irradiance on a horizontal surface at (r, mu_s) from the whole sky
// (single and multiple scattering), W m^-2 nm^-1.
fn get_sky_irradiance(atm: AtmosphereParams, lut: texture_2d<f32>, r: f32, mu_s: f32) -> vec3<f32> {
    let size = sky_irradiance_lut_size();
    return lut_bilinear(lut, sky_lut_uv(atm, r, mu_s, size), size);
}

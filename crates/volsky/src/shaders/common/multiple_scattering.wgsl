// Multiple scattering after Hillaire 2020 ("A scalable and production ready
// sky and atmosphere rendering technique", section 5.5) with the second
// order's Rayleigh anisotropy kept, and the sky's irradiance on the ground.
// Two small tables over (cos sun zenith mu_s, radius r), built when the
// atmosphere changes (atmosphere::SkyLuts):
// - multiple_scattering_lut: at each (r, mu_s), per unit solar irradiance,
//   (1) the isotropic source of every order from the second on per unit
//   scattering coefficient: the mean over the sphere of L_1, the sunlight
//   scattered once towards the point (with the phase functions and the
//   ground's bounce), times Hillaire's 1 / (1 - f_ms) for the orders above;
//   (2) the second order's anisotropic part per unit Rayleigh scattering
//   coefficient. Rayleigh's phase function has Legendre terms 0 and 2 only,
//   so its convolution with L_1 is exact from L_1's spherical harmonics of
//   degree 0 and 2 (Funk-Hecke: degree 2 times 1/10). In the frame with z
//   up and x horizontal towards the sun, L_1 is even in y, which leaves
//   three degree-2 terms: factors on 3 z^2 - 1, x z and 2 x^2 + z^2 - 1 of
//   the view direction. Mie's second order is taken as isotropic.
//   Twelve numbers per texel, in three rgba tiles side by side along x.
// - sky_irradiance_lut: the irradiance on a horizontal surface from the sky
//   hemisphere, single plus multiple scattering, W m^-2 nm^-1.
// Against reference::multi_order (orders 1 to 4, ground albedo 0.1, 1 m up)
// the sky is within 2.5 % for sun zeniths 0 to 80 degrees, where Hillaire's
// isotropic second order was up to 6.3 % low. Twins:
// reference::multiple_scattering.

#import common::types
#import common::math
#import common::atmosphere
#import common::scattering

// Texture coordinates of (r, mu_s) in a table of `size` texels: mu_s on a
// square-root scale either side of 0 (texels crowd where the sun crosses
// the horizon and the Earth's shadow moves fastest), the altitude on a
// square-root scale (texels crowd near the ground, where the haze is),
// texel centres at the ends.
fn sky_lut_uv(atm: AtmosphereParams, r: f32, mu_s: f32, size: vec2<u32>) -> vec2<f32> {
    let m = clamp_cosine(mu_s);
    let x_mu_s = 0.5 + 0.5 * sign(m) * sqrt(abs(m));
    let x_r = sqrt(clamp((r - atm.bottom_radius) / (atm.top_radius - atm.bottom_radius), 0.0, 1.0));
    return vec2<f32>(get_texture_coord_from_unit_range(x_mu_s, size.x), get_texture_coord_from_unit_range(x_r, size.y));
}

// Inverse of sky_lut_uv: (r, mu_s) at a texture coordinate.
fn get_r_mu_s_from_sky_lut_uv(atm: AtmosphereParams, uv: vec2<f32>, size: vec2<u32>) -> vec2<f32> {
    let x_mu_s = get_unit_range_from_texture_coord(uv.x, size.x);
    let x_r = get_unit_range_from_texture_coord(uv.y, size.y);
    let m = 2.0 * x_mu_s - 1.0;
    return vec2<f32>(atm.bottom_radius + x_r * x_r * (atm.top_radius - atm.bottom_radius), clamp_cosine(m * abs(m)));
}

fn multiple_scattering_lut_size() -> vec2<u32> {
    return vec2<u32>(MULTIPLE_SCATTERING_LUT_WIDTH, MULTIPLE_SCATTERING_LUT_HEIGHT);
}

fn sky_irradiance_lut_size() -> vec2<u32> {
    return vec2<u32>(SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_LUT_HEIGHT);
}

// The multiple-scattering table's texel at (r, mu_s) times E_sun
// (twin: reference::multiple_scattering::MultipleScatteringTexel).
struct MultipleScattering {
    // Per unit scattering coefficient. W m^-2 sr^-1 nm^-1 per m^-1
    isotropic: vec3<f32>,
    // Per unit Rayleigh scattering coefficient, the factors on 3 z^2 - 1,
    // x z and 2 x^2 + z^2 - 1. W m^-2 sr^-1 nm^-1 per m^-1
    rayleigh_l2_z: vec3<f32>,
    rayleigh_l2_xz: vec3<f32>,
    rayleigh_l2_x: vec3<f32>,
}

// lut_bilinear of the three tiles at uv, with one set of taps.
fn multiple_scattering_bilinear(lut: texture_2d<f32>, uv: vec2<f32>) -> MultipleScattering {
    let size = multiple_scattering_lut_size();
    let taps = lut_bilinear_taps(uv, size);
    let t0 = lut_bilinear_load(lut, taps, 0u);
    let t1 = lut_bilinear_load(lut, taps, size.x);
    let t2 = lut_bilinear_load(lut, taps, 2u * size.x);
    var ms: MultipleScattering;
    ms.isotropic = t0.xyz;
    ms.rayleigh_l2_z = vec3<f32>(t0.w, t1.xy);
    ms.rayleigh_l2_xz = vec3<f32>(t1.zw, t2.x);
    ms.rayleigh_l2_x = t2.yzw;
    return ms;
}

// The table at (r, mu_s) times E_sun. Callers skip it when the atmosphere
// has multiple scattering off (multiple_scattering_in_scattering).
fn get_multiple_scattering(atm: AtmosphereParams, lut: texture_2d<f32>, r: f32, mu_s: f32) -> MultipleScattering {
    var ms = multiple_scattering_bilinear(lut, sky_lut_uv(atm, r, mu_s, multiple_scattering_lut_size()));
    ms.isotropic *= atm.solar_irradiance;
    ms.rayleigh_l2_z *= atm.solar_irradiance;
    ms.rayleigh_l2_xz *= atm.solar_irradiance;
    ms.rayleigh_l2_x *= atm.solar_irradiance;
    return ms;
}

// The view direction's component along the horizontal towards the sun,
// from nu = dir . sun, its vertical component z and mu_s; 0 when the sun is
// at the zenith or the nadir, where the texel is symmetric about the
// vertical. Twin: reference::multiple_scattering::view_towards_sun.
fn view_towards_sun(nu: f32, z: f32, mu_s: f32) -> f32 {
    let s2 = 1.0 - mu_s * mu_s;
    return select(0.0, clamp((nu - z * mu_s) * inverseSqrt(max(s2, 1e-6)), -1.0, 1.0), s2 > 1e-6);
}

// The source per metre of light scattered twice or more towards -dir at a
// point (offset to_p from the planet centre, layer densities given):
// sigma_s times the isotropic term plus sigma_s_R times the second order's
// Rayleigh anisotropy. It is added at every step of a march, unshadowed;
// zero, without reading the table, when multiple scattering is off.
// W m^-2 sr^-1 nm^-1 per m
fn multiple_scattering_in_scattering(
    atm: AtmosphereParams,
    lut: texture_2d<f32>,
    to_p: vec3<f32>,
    densities: vec3<f32>,
    sun_direction: vec3<f32>,
    dir: vec3<f32>,
) -> vec3<f32> {
    return multiple_scattering_from_per_unit(atm, multiple_scattering_per_unit(atm, lut, to_p, sun_direction, dir),
        densities);
}

// multiple_scattering_in_scattering per unit scattering coefficient at a
// point (offset to_p from the planet centre), for the view along dir: the
// source is max(sigma_s_M mie + sigma_s_R rayleigh, 0). Both zero, without
// reading the table, when multiple scattering is off. Twin:
// reference::multiple_scattering::MultipleScatteringPerUnit::at.
struct MultipleScatteringPerUnit {
    // W m^-2 sr^-1 nm^-1 per m^-1
    mie: vec3<f32>,
    rayleigh: vec3<f32>,
}

fn multiple_scattering_per_unit(atm: AtmosphereParams, lut: texture_2d<f32>, to_p: vec3<f32>,
    sun_direction: vec3<f32>, dir: vec3<f32>) -> MultipleScatteringPerUnit {
    if atm.multiple_scattering == 0.0 {
        return MultipleScatteringPerUnit(vec3<f32>(0.0), vec3<f32>(0.0));
    }
    let r = length(to_p);
    let mu_s = dot(to_p, sun_direction) / r;
    let z = dot(to_p, dir) / r;
    let x = view_towards_sun(dot(dir, sun_direction), z, mu_s);
    let ms = get_multiple_scattering(atm, lut, r, mu_s);
    return MultipleScatteringPerUnit(ms.isotropic, ms.isotropic + rayleigh_l2_shape(ms, z, x));
}

// The parabola through a, m and b at w = 0, 1/2 and 1, at w. Twin:
// MultipleScatteringPerUnit::quadratic.
fn quadratic_multiple_scattering(a: MultipleScatteringPerUnit, m: MultipleScatteringPerUnit,
    b: MultipleScatteringPerUnit, w: f32) -> MultipleScatteringPerUnit {
    let q = vec3<f32>(2.0 * (w - 0.5) * (w - 1.0), -4.0 * w * (w - 1.0), 2.0 * w * (w - 0.5));
    return MultipleScatteringPerUnit(q.x * a.mie + q.y * m.mie + q.z * b.mie,
        q.x * a.rayleigh + q.y * m.rayleigh + q.z * b.rayleigh);
}

// The source per metre from per-unit terms and the layer densities. Twin:
// MultipleScatteringPerUnit::source. W m^-2 sr^-1 nm^-1 per m
fn multiple_scattering_from_per_unit(atm: AtmosphereParams, u: MultipleScatteringPerUnit,
    densities: vec3<f32>) -> vec3<f32> {
    return max(atm.mie_scattering * densities.y * u.mie + atm.rayleigh_scattering * densities.x * u.rayleigh,
        vec3<f32>(0.0));
}

// The air at a point as a source: the radiance it scatters towards -dir
// per metre, the sun's single scattering (sun_in_scattering) times the
// sun's visibility there plus multiple scattering (unshadowed, as in the
// marches), and its extinction. far/interpolate.wgsl carries a marched
// ray's in-scattering to its neighbours' ends with it (carry_by_source).
// Twin: reference::multiple_scattering::air_source.
struct AirSource {
    // W m^-2 sr^-1 nm^-1 per metre
    j: vec3<f32>,
    // 1/m
    sigma_t: vec3<f32>,
}

fn air_source(
    atm: AtmosphereParams,
    optical_depth: texture_2d<f32>,
    multiple_scattering: texture_2d<f32>,
    to_p: vec3<f32>,
    sun_direction: vec3<f32>,
    dir: vec3<f32>,
    visibility: f32,
) -> AirSource {
    let densities = get_layer_densities(atm, length(to_p) - atm.bottom_radius);
    let nu = dot(dir, sun_direction);
    let j = visibility * sun_in_scattering(atm, optical_depth, to_p, densities, sun_direction,
        rayleigh_phase_function(nu), mie_phase_function(atm.mie_g, nu))
        + multiple_scattering_in_scattering(atm, multiple_scattering, to_p, densities, sun_direction, dir);
    return AirSource(j, get_extinction(atm, densities));
}

// The second order's anisotropic part per unit Rayleigh scattering
// coefficient for the view direction (x, ., z) of the texel's frame.
// Twin: reference::multiple_scattering::rayleigh_l2_shape.
fn rayleigh_l2_shape(ms: MultipleScattering, z: f32, x: f32) -> vec3<f32> {
    return ms.rayleigh_l2_z * (3.0 * z * z - 1.0) + ms.rayleigh_l2_xz * (x * z)
        + ms.rayleigh_l2_x * (2.0 * x * x + z * z - 1.0);
}

// Irradiance on a horizontal surface at (r, mu_s) from the whole sky
// (single and multiple scattering), W m^-2 nm^-1.
fn get_sky_irradiance(atm: AtmosphereParams, lut: texture_2d<f32>, r: f32, mu_s: f32) -> vec3<f32> {
    let size = sky_irradiance_lut_size();
    return lut_bilinear(lut, sky_lut_uv(atm, r, mu_s, size), size);
}

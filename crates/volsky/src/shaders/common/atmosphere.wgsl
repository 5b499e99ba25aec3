// The physical atmosphere: layer densities, ray/sphere distances, the optical
// depth table of Tan et al. 2020 eq. 3 and its mapping, phase functions.
// Every function has a Rust twin of the same name in reference::atmosphere.

#import common::types
#import common::math

// Distance along a ray from radius r with direction cosine mu to the top of the
// atmosphere: the positive root of |p + d v|^2 = top^2. The discriminant is
// written as (top - r)(top + r) + (r mu)^2 so that f32 keeps its precision
// when r is close to top.
fn distance_to_top_atmosphere_boundary(atm: AtmosphereParams, r: f32, mu: f32) -> f32 {
    let discriminant = (atm.top_radius - r) * (atm.top_radius + r) + r * r * mu * mu;
    return max(-r * mu + safe_sqrt(discriminant), 0.0);
}

// Distance to the ground (nearest root of |p + d v| = bottom_radius).
fn distance_to_bottom_atmosphere_boundary(atm: AtmosphereParams, r: f32, mu: f32) -> f32 {
    let discriminant = r * r * mu * mu - (r - atm.bottom_radius) * (r + atm.bottom_radius);
    return max(-r * mu - safe_sqrt(discriminant), 0.0);
}

fn ray_intersects_ground(atm: AtmosphereParams, r: f32, mu: f32) -> bool {
    return mu < 0.0 && r * r * mu * mu - (r - atm.bottom_radius) * (r + atm.bottom_radius) >= 0.0;
}

// Relative densities (Rayleigh, Mie, ozone) at altitude h: two exponential
// layers and the ozone tent, 1 at its peak and 0 beyond half_width from it.
fn get_layer_densities(atm: AtmosphereParams, h: f32) -> vec3<f32> {
    let hh = max(h, 0.0);
    let rayleigh = exp(-hh / atm.rayleigh_scale_height);
    let mie = exp(-hh / atm.mie_scale_height);
    let ozone = max(0.0, 1.0 - abs(hh - atm.ozone_center_altitude) / atm.ozone_half_width);
    return vec3<f32>(rayleigh, mie, ozone);
}

// Extinction coefficient sigma_t (m^-1) from the layer densities.
fn get_extinction(atm: AtmosphereParams, densities: vec3<f32>) -> vec3<f32> {
    return atm.rayleigh_scattering * densities.x + atm.mie_extinction * densities.y
        + atm.ozone_absorption * densities.z;
}

// Column densities (m) of the three layers from (r, mu) to the top of the
// atmosphere, by the trapezoidal rule with `steps` intervals. This fills the
// optical depth table T[h, cos phi] of eq. 3: optical depth = beta . column.
fn compute_optical_depth_to_top_atmosphere_boundary(
    atm: AtmosphereParams, r: f32, mu: f32, steps: u32
) -> vec3<f32> {
    let d = distance_to_top_atmosphere_boundary(atm, r, mu);
    let dx = d / f32(steps);
    var column = vec3<f32>(0.0);
    for (var i = 0u; i <= steps; i += 1u) {
        let d_i = f32(i) * dx;
        // Distance to the planet centre at d_i (law of cosines).
        let r_i = sqrt(d_i * d_i + 2.0 * r * mu * d_i + r * r);
        let weight = select(1.0, 0.5, i == 0u || i == steps);
        column += get_layer_densities(atm, r_i - atm.bottom_radius) * (weight * dx);
    }
    return column;
}

// Bruneton's mapping of (r, mu) to the table: x_r = rho / H is the distance to
// the horizon over its maximum, and x_mu the distance to the top of the
// atmosphere between its extremes for this r. Rays towards the horizon thus
// get most of the texels, which keeps precision where the table varies fast.
fn optical_depth_lut_uv_from_r_mu(atm: AtmosphereParams, r: f32, mu: f32) -> vec2<f32> {
    let big_h = sqrt(atm.top_radius * atm.top_radius - atm.bottom_radius * atm.bottom_radius);
    let rho = safe_sqrt((r - atm.bottom_radius) * (r + atm.bottom_radius));
    let d = distance_to_top_atmosphere_boundary(atm, r, mu);
    let d_min = atm.top_radius - r;
    let d_max = rho + big_h;
    let x_mu = clamp((d - d_min) / max(d_max - d_min, 1e-3), 0.0, 1.0);
    let x_r = clamp(rho / big_h, 0.0, 1.0);
    return vec2<f32>(
        get_texture_coord_from_unit_range(x_mu, OPTICAL_DEPTH_LUT_WIDTH),
        get_texture_coord_from_unit_range(x_r, OPTICAL_DEPTH_LUT_HEIGHT)
    );
}

// Inverse of optical_depth_lut_uv_from_r_mu; returns (r, mu).
fn get_r_mu_from_optical_depth_lut_uv(atm: AtmosphereParams, uv: vec2<f32>) -> vec2<f32> {
    let x_mu = get_unit_range_from_texture_coord(uv.x, OPTICAL_DEPTH_LUT_WIDTH);
    let x_r = get_unit_range_from_texture_coord(uv.y, OPTICAL_DEPTH_LUT_HEIGHT);
    let big_h = sqrt(atm.top_radius * atm.top_radius - atm.bottom_radius * atm.bottom_radius);
    let rho = big_h * x_r;
    let r = sqrt(rho * rho + atm.bottom_radius * atm.bottom_radius);
    let d_min = atm.top_radius - r;
    let d_max = rho + big_h;
    let d = d_min + x_mu * (d_max - d_min);
    var mu = 1.0;
    if d > 0.0 {
        mu = clamp_cosine((big_h * big_h - rho * rho - d * d) / (2.0 * r * d));
    }
    return vec2<f32>(r, mu);
}

// A table's rgb at texture coordinate uv, bilinearly interpolated by hand so
// that the tables need no filterable-float feature and the CPU twins are
// exact.
fn lut_bilinear(lut: texture_2d<f32>, uv: vec2<f32>, size: vec2<u32>) -> vec3<f32> {
    return lut_bilinear_load(lut, lut_bilinear_taps(uv, size), 0u).xyz;
}

// The four texels and weights of a bilinear lookup at uv in a table of
// `size` texels, clamped to its edge texels.
struct BilinearTaps {
    i0: vec2<u32>,
    i1: vec2<u32>,
    f: vec2<f32>,
}

fn lut_bilinear_taps(uv: vec2<f32>, size: vec2<u32>) -> BilinearTaps {
    let n = vec2<f32>(size);
    let x = clamp(uv * n - 0.5, vec2<f32>(0.0), n - 1.0);
    let i0 = vec2<u32>(floor(x));
    return BilinearTaps(i0, min(i0 + 1u, size - 1u), x - floor(x));
}

// The table texels that this invocation has read (4 per lookup), for the
// work counts that benchmarks report beside times: the passes that count
// them add them to group 0's table_reads (common::table_count).
var<private> table_texels: u32;

// The lookup with those taps in the tile that starts x_offset texels along x.
fn lut_bilinear_load(lut: texture_2d<f32>, t: BilinearTaps, x_offset: u32) -> vec4<f32> {
    table_texels += 4u;
    let c00 = textureLoad(lut, vec2<u32>(x_offset + t.i0.x, t.i0.y), 0);
    let c10 = textureLoad(lut, vec2<u32>(x_offset + t.i1.x, t.i0.y), 0);
    let c01 = textureLoad(lut, vec2<u32>(x_offset + t.i0.x, t.i1.y), 0);
    let c11 = textureLoad(lut, vec2<u32>(x_offset + t.i1.x, t.i1.y), 0);
    return mix(mix(c00, c10, t.f.x), mix(c01, c11, t.f.x), t.f.y);
}

// Column densities from the table (lut_bilinear).
fn get_optical_depth_to_top_atmosphere_boundary(
    atm: AtmosphereParams, lut: texture_2d<f32>, r: f32, mu: f32
) -> vec3<f32> {
    return lut_bilinear(lut, optical_depth_lut_uv_from_r_mu(atm, r, mu),
        vec2<u32>(OPTICAL_DEPTH_LUT_WIDTH, OPTICAL_DEPTH_LUT_HEIGHT));
}

// Eq. 3: T = exp(-(beta_R * column_R + beta_M * column_M + beta_O * column_O)).
fn transmittance_from_optical_depth(atm: AtmosphereParams, column: vec3<f32>) -> vec3<f32> {
    return exp(-(atm.rayleigh_scattering * column.x + atm.mie_extinction * column.y
        + atm.ozone_absorption * column.z));
}

// Transmittance from (r, mu) to the top of the atmosphere, ignoring the planet.
fn get_transmittance_to_top_atmosphere_boundary(
    atm: AtmosphereParams, lut: texture_2d<f32>, r: f32, mu: f32
) -> vec3<f32> {
    return transmittance_from_optical_depth(atm, get_optical_depth_to_top_atmosphere_boundary(atm, lut, r, mu));
}

// Transmittance over the first d metres of the ray from (r, mu), from two
// table lookups (Bruneton 2017): the ratio of the transmittances to the top
// of the atmosphere from both ends, taken looking down (-mu) when the ray
// meets the ground sphere, so that neither lookup crosses the planet.
fn get_transmittance_along_ray(
    atm: AtmosphereParams, lut: texture_2d<f32>, r: f32, mu: f32, d: f32, hits_ground: bool
) -> vec3<f32> {
    let r_d = clamp(sqrt(d * d + 2.0 * r * mu * d + r * r), atm.bottom_radius, atm.top_radius);
    let mu_d = clamp_cosine((r * mu + d) / r_d);
    let r0 = min(r, atm.top_radius);
    // Two lookups whichever way the ray goes: their ends and the sign of the
    // cosines are selected rather than branched on.
    let s = select(1.0, -1.0, hits_ground);
    let column = get_optical_depth_to_top_atmosphere_boundary(atm, lut, select(r0, r_d, hits_ground),
            s * select(mu, mu_d, hits_ground))
        - get_optical_depth_to_top_atmosphere_boundary(atm, lut, select(r_d, r0, hits_ground),
            s * select(mu_d, mu, hits_ground));
    return transmittance_from_optical_depth(atm, max(column, vec3<f32>(0.0)));
}

// Transmittance of sunlight reaching (r, mu_s), with the planet's shadow: the
// fraction of the sun disk above the horizon, approximated by a smoothstep
// over the disk's angular size (Bruneton 2017).
fn get_transmittance_to_sun(atm: AtmosphereParams, lut: texture_2d<f32>, r: f32, mu_s: f32) -> vec3<f32> {
    let sin_theta_h = min(atm.bottom_radius / r, 1.0);
    let cos_theta_h = -safe_sqrt(1.0 - sin_theta_h * sin_theta_h);
    let edge = sin_theta_h * atm.sun_angular_radius;
    let visible = smoothstep(-edge, edge, mu_s - cos_theta_h);
    return get_transmittance_to_top_atmosphere_boundary(atm, lut, r, mu_s) * visible;
}

// Rayleigh phase function 3/(16 pi) (1 + nu^2), units sr^-1.
fn rayleigh_phase_function(nu: f32) -> f32 {
    return 3.0 / (16.0 * PI) * (1.0 + nu * nu);
}

// Cornette-Shanks phase function, normalised to 1 over the sphere.
fn mie_phase_function(g: f32, nu: f32) -> f32 {
    let k = 3.0 / (8.0 * PI) * (1.0 - g * g) / (2.0 + g * g);
    return k * (1.0 + nu * nu) / pow(max(1.0 + g * g - 2.0 * g * nu, 1e-6), 1.5);
}

// Radiance of the sun disk seen through nothing: irradiance over the disk's
// solid angle (pi alpha^2 in the small-angle limit), W m^-2 sr^-1 nm^-1.
fn sun_disk_radiance(atm: AtmosphereParams, nu: f32) -> vec3<f32> {
    if nu < cos(atm.sun_angular_radius) {
        return vec3<f32>(0.0);
    }
    return atm.solar_irradiance / (PI * atm.sun_angular_radius * atm.sun_angular_radius);
}

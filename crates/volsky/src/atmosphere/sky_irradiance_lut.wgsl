// Compute pass: the sky's irradiance on a horizontal surface over (r, mu_s)
// (common::multiple_scattering), per unit solar irradiance, after the
// multiple-scattering table. Each texel sums over SKY_IRRADIANCE_RINGS rings
// of equal solid angle on the upper hemisphere, as many azimuths on each,
// the radiance of the sky along each ray (single scattering with its phase
// functions, plus the multiple-scattering term; SKY_IRRADIANCE_STEPS
// midpoint steps to the top of the atmosphere) times the cosine to the
// vertical. Rust: atmosphere::SkyLuts; twin:
// reference::multiple_scattering::SkyIrradianceTable::build.

#import common::types
#import common::math
#import common::atmosphere
#import common::scattering
#import common::multiple_scattering

@group(0) @binding(0) var<uniform> atmosphere: AtmosphereParams;
@group(0) @binding(1) var optical_depth_lut: texture_2d<f32>;
@group(0) @binding(2) var multiple_scattering_lut: texture_2d<f32>;
@group(0) @binding(3) var sky_irradiance_lut: texture_storage_2d<rgba32float, write>;

// Sky radiance per unit solar irradiance from (0, 0, r) along dir (upward).
fn sky_ray_radiance(r: f32, dir: vec3<f32>, sun: vec3<f32>) -> vec3<f32> {
    let t_end = distance_to_top_atmosphere_boundary(atmosphere, r, dir.z);
    let dt = t_end / f32(SKY_IRRADIANCE_STEPS);
    let nu = dot(dir, sun);
    let phase_r = rayleigh_phase_function(nu);
    let phase_m = mie_phase_function(atmosphere.mie_g, nu);
    var l = vec3<f32>(0.0);
    var t = vec3<f32>(1.0);
    for (var i = 0u; i < SKY_IRRADIANCE_STEPS; i += 1u) {
        let p = vec3<f32>(0.0, 0.0, r) + dir * ((f32(i) + 0.5) * dt);
        let r_p = length(p);
        let mu_s = dot(p, sun) / r_p;
        let densities = get_layer_densities(atmosphere, r_p - atmosphere.bottom_radius);
        let sigma_t = get_extinction(atmosphere, densities);
        let single = get_transmittance_to_sun(atmosphere, optical_depth_lut, r_p, mu_s)
            * (atmosphere.rayleigh_scattering * densities.x * phase_r + atmosphere.mie_scattering * densities.y * phase_m);
        let size = multiple_scattering_lut_size();
        let multiple = (atmosphere.rayleigh_scattering * densities.x + atmosphere.mie_scattering * densities.y)
            * lut_bilinear(multiple_scattering_lut, sky_lut_uv(atmosphere, r_p, mu_s, size), size)
            * atmosphere.multiple_scattering;
        l += t * (single + multiple) * segment_integral(sigma_t, dt);
        t *= exp(-sigma_t * dt);
    }
    return l;
}

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = sky_irradiance_lut_size();
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size);
    let r_mu_s = get_r_mu_s_from_sky_lut_uv(atmosphere, uv, size);
    let sun = vec3<f32>(safe_sqrt(1.0 - r_mu_s.y * r_mu_s.y), 0.0, r_mu_s.y);
    let n = SKY_IRRADIANCE_RINGS;
    var e = vec3<f32>(0.0);
    for (var i = 0u; i < n * n; i += 1u) {
        let cos_theta = (f32(i / n) + 0.5) / f32(n);
        let phi = 2.0 * PI * (f32(i % n) + 0.5) / f32(n);
        let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
        let dir = vec3<f32>(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
        // Solid angle 2 pi / n^2 each, times the cosine.
        e += sky_ray_radiance(r_mu_s.x, dir, sun) * (cos_theta * 2.0 * PI / f32(n * n));
    }
    textureStore(sky_irradiance_lut, id.xy, vec4<f32>(e, 0.0));
}

// Compute pass: the multiple-scattering table Psi_ms(r, mu_s) of Hillaire
// 2020 (common::multiple_scattering), per unit solar irradiance. Each texel
// places a point at radius r on the z axis with the sun at mu_s and sums,
// over MULTIPLE_SCATTERING_RINGS^2 directions spread evenly over the
// sphere, the light scattered once along each ray towards the point with an
// isotropic phase (L_2, with the ground's Lambertian bounce where the ray
// meets it) and the fraction of light of unit radiance from every direction
// that the medium along the ray scatters back towards the point (f_ms,
// Hillaire's eq. 7-8: no phase function inside the ray's integral, the
// isotropic one outside); infinite orders are L_2 / (1 - f_ms). Rust: atmosphere::SkyLuts;
// twin: reference::multiple_scattering::build_multiple_scattering_table.

#import common::types
#import common::math
#import common::atmosphere
#import common::scattering
#import common::multiple_scattering

@group(0) @binding(0) var<uniform> atmosphere: AtmosphereParams;
@group(0) @binding(1) var optical_depth_lut: texture_2d<f32>;
@group(0) @binding(2) var multiple_scattering_lut: texture_storage_2d<rgba32float, write>;

// Direction i of the sphere's even spread: MULTIPLE_SCATTERING_RINGS rings of
// equal solid angle (cos theta uniform), as many azimuths on each.
fn sphere_direction(i: u32) -> vec3<f32> {
    let n = MULTIPLE_SCATTERING_RINGS;
    let cos_theta = 1.0 - 2.0 * (f32(i / n) + 0.5) / f32(n);
    let phi = 2.0 * PI * (f32(i % n) + 0.5) / f32(n);
    let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
    return vec3<f32>(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
}

// (L', f') of one ray from (0, 0, r) along dir, per unit solar irradiance,
// with MULTIPLE_SCATTERING_STEPS midpoint steps to the ground or the top.
fn multiple_scattering_ray(r: f32, dir: vec3<f32>, sun: vec3<f32>) -> array<vec3<f32>, 2> {
    let mu = dir.z;
    let hits_ground = ray_intersects_ground(atmosphere, r, mu);
    let t_end = select(distance_to_top_atmosphere_boundary(atmosphere, r, mu),
        distance_to_bottom_atmosphere_boundary(atmosphere, r, mu), hits_ground);
    let dt = t_end / f32(MULTIPLE_SCATTERING_STEPS);
    let isotropic = 1.0 / (4.0 * PI);
    var l = vec3<f32>(0.0);
    var f = vec3<f32>(0.0);
    var t = vec3<f32>(1.0);
    for (var i = 0u; i < MULTIPLE_SCATTERING_STEPS; i += 1u) {
        let p = vec3<f32>(0.0, 0.0, r) + dir * ((f32(i) + 0.5) * dt);
        let r_p = length(p);
        let densities = get_layer_densities(atmosphere, r_p - atmosphere.bottom_radius);
        let sigma_t = get_extinction(atmosphere, densities);
        let sigma_s = atmosphere.rayleigh_scattering * densities.x + atmosphere.mie_scattering * densities.y;
        let w = t * sigma_s * segment_integral(sigma_t, dt);
        l += w * isotropic * get_transmittance_to_sun(atmosphere, optical_depth_lut, r_p, dot(p, sun) / r_p);
        f += w;
        t *= exp(-sigma_t * dt);
    }
    if hits_ground {
        let ground = vec3<f32>(0.0, 0.0, r) + dir * t_end;
        let mu_s = dot(ground, sun) / length(ground);
        l += t * get_transmittance_to_sun(atmosphere, optical_depth_lut, atmosphere.bottom_radius, mu_s)
            * (max(mu_s, 0.0) * atmosphere.ground_albedo / PI);
    }
    return array<vec3<f32>, 2>(l, f);
}

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = multiple_scattering_lut_size();
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size);
    let r_mu_s = get_r_mu_s_from_sky_lut_uv(atmosphere, uv, size);
    let sun = vec3<f32>(safe_sqrt(1.0 - r_mu_s.y * r_mu_s.y), 0.0, r_mu_s.y);
    let n = MULTIPLE_SCATTERING_RINGS * MULTIPLE_SCATTERING_RINGS;
    var l2 = vec3<f32>(0.0);
    var f_ms = vec3<f32>(0.0);
    for (var i = 0u; i < n; i += 1u) {
        // Each direction's solid angle 4 pi / n times the isotropic phase 1 / (4 pi).
        let lf = multiple_scattering_ray(r_mu_s.x, sphere_direction(i), sun);
        l2 += lf[0] / f32(n);
        f_ms += lf[1] / f32(n);
    }
    // f_ms < 1 (each ray scatters back at most sigma_s / sigma_t of the
    // light); the floor only keeps f32 finite for an optically thick,
    // non-absorbing atmosphere, where f_ms comes within rounding of 1.
    textureStore(multiple_scattering_lut, id.xy, vec4<f32>(l2 / max(1.0 - f_ms, vec3<f32>(1e-3)), 0.0));
}

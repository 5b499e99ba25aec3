// Compute pass: the multiple-scattering table (common::multiple_scattering),
// per unit solar irradiance. Each texel places a point at radius r on the z
// axis with the sun at mu_s in the xz plane and sums, over
// MULTIPLE_SCATTERING_RINGS^2 directions spread evenly over the sphere, the
// sunlight scattered once along each ray towards the point (L_1) and the
// fraction of light of unit radiance from every direction that the medium
// along the ray scatters back towards the point (f_ms, Hillaire 2020's eq.
// 7-8: no phase function inside the ray's integral, the isotropic one
// outside). Orders above the second are isotropic, Hillaire's geometric
// series: the second order's mean times 1 / (1 - f_ms). Rust:
// atmosphere::SkyLuts; twin:
// reference::multiple_scattering::build_multiple_scattering_table.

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

// (L_1, f') of one ray from (0, 0, r) along dir, per unit solar irradiance,
// with MULTIPLE_SCATTERING_STEPS midpoint steps to the ground or the top:
// the sunlight scattered once towards the point from dir (the phase
// functions at dir . sun, and the ground's Lambertian bounce where the ray
// meets it), and the fraction of light of unit radiance that the ray's
// medium scatters (Hillaire's f_ms integrand, no phase function).
fn multiple_scattering_ray(r: f32, dir: vec3<f32>, sun: vec3<f32>) -> array<vec3<f32>, 2> {
    let mu = dir.z;
    let hits_ground = ray_intersects_ground(atmosphere, r, mu);
    let t_end = select(distance_to_top_atmosphere_boundary(atmosphere, r, mu),
        distance_to_bottom_atmosphere_boundary(atmosphere, r, mu), hits_ground);
    let dt = t_end / f32(MULTIPLE_SCATTERING_STEPS);
    let nu = dot(dir, sun);
    let phase_r = rayleigh_phase_function(nu);
    let phase_m = mie_phase_function(atmosphere.mie_g, nu);
    var l = vec3<f32>(0.0);
    var f = vec3<f32>(0.0);
    var t = vec3<f32>(1.0);
    for (var i = 0u; i < MULTIPLE_SCATTERING_STEPS; i += 1u) {
        let p = vec3<f32>(0.0, 0.0, r) + dir * ((f32(i) + 0.5) * dt);
        let r_p = length(p);
        let densities = get_layer_densities(atmosphere, r_p - atmosphere.bottom_radius);
        let sigma_t = get_extinction(atmosphere, densities);
        let sigma_r = atmosphere.rayleigh_scattering * densities.x;
        let sigma_m = atmosphere.mie_scattering * densities.y;
        let w = t * segment_integral(sigma_t, dt);
        l += w * (sigma_r * phase_r + sigma_m * phase_m)
            * get_transmittance_to_sun(atmosphere, optical_depth_lut, r_p, dot(p, sun) / r_p);
        f += w * (sigma_r + sigma_m);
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
    // The means over the sphere of L_1, f' and L_1 times the degree-2
    // shapes. The first is the isotropic source of the second order; the
    // shapes' means times 4 pi (the sphere's solid angle), the harmonics'
    // constants squared and Rayleigh's 1/10 are its anisotropic factors.
    var mean = vec3<f32>(0.0);
    var f_ms = vec3<f32>(0.0);
    var l2_z = vec3<f32>(0.0);
    var l2_xz = vec3<f32>(0.0);
    var l2_x = vec3<f32>(0.0);
    for (var i = 0u; i < n; i += 1u) {
        let d = sphere_direction(i);
        let lf = multiple_scattering_ray(r_mu_s.x, d, sun);
        mean += lf[0];
        f_ms += lf[1];
        l2_z += lf[0] * (3.0 * d.z * d.z - 1.0);
        l2_xz += lf[0] * (d.x * d.z);
        l2_x += lf[0] * (d.x * d.x - d.y * d.y);
    }
    let per_direction = 1.0 / f32(n);
    let k = 4.0 * PI * per_direction * RAYLEIGH_PHASE_L2;
    // f_ms < 1 (each ray scatters back at most sigma_s / sigma_t of the
    // light); the floor only keeps f32 finite for an optically thick,
    // non-absorbing atmosphere, where f_ms comes within rounding of 1.
    let iso = mean * per_direction / max(1.0 - f_ms * per_direction, vec3<f32>(1e-3));
    let a = l2_z * (k * SH_L2_Z * SH_L2_Z);
    let b = l2_xz * (k * SH_L2_XZ * SH_L2_XZ);
    let c = l2_x * (k * SH_L2_X * SH_L2_X);
    textureStore(multiple_scattering_lut, id.xy, vec4<f32>(iso, a.x));
    textureStore(multiple_scattering_lut, vec2<u32>(id.x + size.x, id.y), vec4<f32>(a.yz, b.xy));
    textureStore(multiple_scattering_lut, vec2<u32>(id.x + 2u * size.x, id.y), vec4<f32>(b.z, c));
}

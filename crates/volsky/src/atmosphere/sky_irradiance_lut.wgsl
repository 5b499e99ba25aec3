// Compute pass: the sky's irradiance on a horizontal surface over (r, mu_s)
// (common::multiple_scattering), W m^-2 nm^-1, after the multiple-scattering
// table. Each texel sums over SKY_IRRADIANCE_RINGS rings of equal solid angle
// on the upper hemisphere, as many azimuths on each, the radiance of the sky
// along each ray (integrate_single_scattering, the sky's own integral: single
// scattering plus the multiple-scattering term, SKY_IRRADIANCE_STEPS steps to
// the top of the atmosphere) times the cosine to the vertical. Rust:
// atmosphere::SkyLuts; twin:
// reference::multiple_scattering::build_sky_irradiance_table.

#import common::types
#import common::math
#import common::atmosphere
#import common::multiple_scattering
#import common::single_scattering

@group(0) @binding(0) var<uniform> atmosphere: AtmosphereParams;
@group(0) @binding(1) var optical_depth_lut: texture_2d<f32>;
@group(0) @binding(2) var multiple_scattering_lut: texture_2d<f32>;
@group(0) @binding(3) var sky_irradiance_lut: texture_storage_2d<rgba32float, write>;

// The sky is integrated without terrain: every point sees the sun.
fn light_visibility(p: vec3<f32>) -> f32 {
    return 1.0;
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
        let origin = vec3<f32>(0.0, 0.0, r_mu_s.x);
        let t_end = distance_to_top_atmosphere_boundary(atmosphere, r_mu_s.x, cos_theta);
        let sky = integrate_single_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut, vec3<f32>(0.0),
            sun, origin, dir, 0.0, t_end, SKY_IRRADIANCE_STEPS);
        e += sky.inscatter * (cos_theta * 2.0 * PI / f32(n * n));
    }
    textureStore(sky_irradiance_lut, id.xy, vec4<f32>(e, 0.0));
}

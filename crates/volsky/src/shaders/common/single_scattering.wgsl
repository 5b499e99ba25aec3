// Brute-force scattering of sunlight along a ray: single scattering, shadowed,
// plus the multiple-scattering table's term, unshadowed. Twin:
// reference::single_scattering.
//
// The entry file defines
//   fn light_visibility(p: vec3<f32>) -> f32
// (shadow map, or 1 for probes): WGSL has no function pointers.

#import common::types
#import common::atmosphere
#import common::scattering
#import common::multiple_scattering

// L = sum_i T(0, t_i) J(t_i) (1 - exp(-sigma_t dt)) / sigma_t with
// J = E_sun T_sun V (sigma_s_R P_R + sigma_s_M P_M) + J_ms
// (J_ms: multiple_scattering_in_scattering): midpoint sampling of
// `steps` equal segments between t_start and t_end, each treated as
// homogeneous. Sun transmittance comes from the optical depth table.
fn integrate_single_scattering(
    atm: AtmosphereParams,
    lut: texture_2d<f32>,
    ms_lut: texture_2d<f32>,
    planet_center: vec3<f32>,
    sun_direction: vec3<f32>,
    origin: vec3<f32>,
    dir: vec3<f32>,
    t_start: f32,
    t_end: f32,
    steps: u32,
) -> Scattering {
    var result: Scattering;
    result.inscatter = vec3<f32>(0.0);
    result.transmittance = vec3<f32>(1.0);
    if t_end <= t_start {
        return result;
    }
    let nu = dot(dir, sun_direction);
    let phase_r = rayleigh_phase_function(nu);
    let phase_m = mie_phase_function(atm.mie_g, nu);
    let dt = (t_end - t_start) / f32(steps);
    for (var i = 0u; i < steps; i += 1u) {
        let t = t_start + (f32(i) + 0.5) * dt;
        let p = origin + dir * t;
        let to_p = p - planet_center;
        let densities = get_layer_densities(atm, length(to_p) - atm.bottom_radius);
        let sigma_t = get_extinction(atm, densities);
        let j = sun_in_scattering(atm, lut, to_p, densities, sun_direction, phase_r, phase_m) * light_visibility(p)
            + multiple_scattering_in_scattering(atm, ms_lut, to_p, densities, sun_direction, dir);
        result.inscatter += result.transmittance * j * segment_integral(sigma_t, dt);
        result.transmittance *= exp(-sigma_t * dt);
    }
    return result;
}

// Compute pass for tests and `volsky probe`: evaluates shared WGSL functions
// at a list of inputs so that tests can compare them with their Rust twins.
// Rust: probe::probe_functions. Each input is (r, mu, mu_s, nu) (and for
// chen2011's rule, (z0, z1, d) = (mu, mu_s, nu)); each output
// row holds PROBE_OUTPUTS floats in the order documented there.

#import common::atmosphere
#import common::bindings
#import common::tree_walk
#import common::scattering
#import common::multiple_scattering

@group(1) @binding(0) var<storage, read> inputs: array<vec4<f32>>;
@group(1) @binding(1) var<storage, read_write> outputs: array<f32>;

@compute @workgroup_size(PROBE_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&inputs) {
        return;
    }
    let input = inputs[i];
    let r = input.x;
    let mu = input.y;
    let mu_s = input.z;
    let nu = input.w;
    let h = r - atmosphere.bottom_radius;
    let densities = get_layer_densities(atmosphere, h);
    let uv = optical_depth_lut_uv_from_r_mu(atmosphere, r, mu);
    let r_mu = get_r_mu_from_optical_depth_lut_uv(atmosphere, uv);
    let column = get_optical_depth_to_top_atmosphere_boundary(atmosphere, optical_depth_lut, r, mu);
    let t_sun = get_transmittance_to_sun(atmosphere, optical_depth_lut, r, mu_s);
    let t_top = get_transmittance_to_top_atmosphere_boundary(atmosphere, optical_depth_lut, r, mu);
    let hits = ray_intersects_ground(atmosphere, r, mu);
    let half = 0.5 * select(distance_to_top_atmosphere_boundary(atmosphere, r, mu),
        distance_to_bottom_atmosphere_boundary(atmosphere, r, mu), hits);
    let t_half = get_transmittance_along_ray(atmosphere, optical_depth_lut, r, mu, half, hits);
    let dir = vec3<f32>(sqrt(max(1.0 - mu * mu, 0.0)), 0.0, mu);
    let sun = vec3<f32>(sqrt(max(1.0 - mu_s * mu_s, 0.0)), 0.0, mu_s);
    let source = air_source(atmosphere, optical_depth_lut, multiple_scattering_lut, vec3<f32>(0.0, 0.0, r),
        sun, dir, 0.5 * (1.0 + mu));
    // A stretch of 1 km, added for mu_s > 0.3 and taken away otherwise.
    let by_source = carry_by_source(source.j, t_top, t_half, source.j, source.sigma_t, select(-1000.0, 1000.0, mu_s > 0.3));
    // The far march's multiple scattering (common::far_march): the
    // parabola through the per-unit terms 2 km behind, at and 2 km ahead
    // of the point along dir, at w = 0.3, with the point's densities.
    let to_p = vec3<f32>(0.0, 0.0, r);
    let ms_q = quadratic_multiple_scattering(
        multiple_scattering_per_unit(atmosphere, multiple_scattering_lut, to_p - 2000.0 * dir, sun, dir),
        multiple_scattering_per_unit(atmosphere, multiple_scattering_lut, to_p, sun, dir),
        multiple_scattering_per_unit(atmosphere, multiple_scattering_lut, to_p + 2000.0 * dir, sun, dir), 0.3);
    let ms_source = multiple_scattering_from_per_unit(atmosphere, ms_q, densities);
    let values = array<f32, PROBE_OUTPUTS>(
        densities.x, densities.y, densities.z,
        rayleigh_phase_function(nu), mie_phase_function(atmosphere.mie_g, nu),
        uv.x, uv.y, r_mu.x, r_mu.y,
        column.x, column.y, column.z,
        t_sun.x, t_sun.y, t_sun.z,
        t_top.x, t_top.y, t_top.z,
        distance_to_top_atmosphere_boundary(atmosphere, r, mu),
        distance_to_bottom_atmosphere_boundary(atmosphere, r, mu),
        select(0.0, 1.0, hits),
        t_half.x, t_half.y, t_half.z,
        rectified_lit_fraction(mu, mu_s, nu),
        source.j.x, source.j.y, source.j.z,
        by_source.x, by_source.y, by_source.z,
        ms_source.x, ms_source.y, ms_source.z,
    );
    for (var k = 0u; k < PROBE_OUTPUTS; k += 1u) {
        outputs[i * PROBE_OUTPUTS + k] = values[k];
    }
}

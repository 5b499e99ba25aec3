// Compute pass: the optical depth table T[h, cos phi] of Tan et al. 2020 eq. 3.
// Each texel holds the Rayleigh, Mie and ozone column densities (m) from its
// (r, mu) to the top of the atmosphere. Rust: atmosphere::OpticalDepthLut.

#import common::types
#import common::atmosphere

@group(0) @binding(0) var<uniform> atmosphere: AtmosphereParams;
@group(0) @binding(1) var optical_depth_lut: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= OPTICAL_DEPTH_LUT_WIDTH || id.y >= OPTICAL_DEPTH_LUT_HEIGHT {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5)
        / vec2<f32>(f32(OPTICAL_DEPTH_LUT_WIDTH), f32(OPTICAL_DEPTH_LUT_HEIGHT));
    let r_mu = get_r_mu_from_optical_depth_lut_uv(atmosphere, uv);
    let column = compute_optical_depth_to_top_atmosphere_boundary(
        atmosphere, r_mu.x, r_mu.y, OPTICAL_DEPTH_LUT_STEPS);
    textureStore(optical_depth_lut, id.xy, vec4<f32>(column, 0.0));
}

// Compute pass: the fog's density volume. One thread per texel of the
// axis-aligned box around the clusters and volumes evaluates their fog at
// the texel's centre (common::media::get_local_fog, noise included) and
// writes its extinction, scattering and scattering-weighted g (the far
// level samples it: common::media::fog_density_sample). Rust: near::Near.

#import common::types
#import common::bindings
#import common::media

@group(1) @binding(0) var fog_density_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(FROXEL_WORKGROUP_SIZE_X, FROXEL_WORKGROUP_SIZE_Y, FROXEL_WORKGROUP_SIZE_Z)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let grid = media.fog_density;
    if any(id >= grid.size) {
        return;
    }
    let q = vec3<f32>(id) + 0.5;
    let p = grid.origin + grid.u / dot(grid.u, grid.u) * q.x + grid.v / dot(grid.v, grid.v) * q.y
        + grid.w / dot(grid.w, grid.w) * q.z;
    let fog = get_local_fog(p);
    textureStore(fog_density_out, id, vec4<f32>(fog.sigma_t, fog.sigma_s, fog.sigma_s_g, 0.0));
}

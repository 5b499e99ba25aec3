// Compute pass: the fog's light-space shadow volume. One thread per column
// along the sun's rays (u, v) steps from the side towards the sun down to
// the far side, summing the clusters' and volumes' extinction between
// texel centres (midpoint samples), and writes at each texel the optical
// depth from its centre towards the sun (common::media::fog_shadow_depth
// reads it; height fog has a closed form and is not in it). Rust:
// near::FogShadow.

#import common::types
#import common::bindings
#import common::media

@group(1) @binding(0) var fog_shadow_out: texture_storage_3d<r32float, write>;

// The camera-relative position of texel coordinate q in a grid (texel
// centres at half-integers).
fn fog_grid_position(grid: FogGrid, q: vec3<f32>) -> vec3<f32> {
    return grid.origin + grid.u / dot(grid.u, grid.u) * q.x + grid.v / dot(grid.v, grid.v) * q.y
        + grid.w / dot(grid.w, grid.w) * q.z;
}

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let grid = media.fog_shadow;
    let n = grid.size;
    if id.x >= n.x || id.y >= n.y {
        return;
    }
    let xy = vec2<f32>(id.xy) + 0.5;
    let dw = grid.step;
    // From the box's sunward face to the top texel's centre: half a texel.
    var depth = get_local_fog(fog_grid_position(grid, vec3<f32>(xy, f32(n.z) - 0.25))).sigma_t * 0.5 * dw;
    textureStore(fog_shadow_out, vec3<u32>(id.xy, n.z - 1u), vec4<f32>(depth, 0.0, 0.0, 0.0));
    for (var k = i32(n.z) - 2; k >= 0; k -= 1) {
        depth += get_local_fog(fog_grid_position(grid, vec3<f32>(xy, f32(k) + 1.0))).sigma_t * dw;
        textureStore(fog_shadow_out, vec3<u32>(id.xy, u32(k)), vec4<f32>(depth, 0.0, 0.0, 0.0));
    }
}

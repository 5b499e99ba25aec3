// Render pass (depth only): the terrain seen from each shadowed spot, one
// tile of the spot shadow atlas per spot (the viewport picks the tile, the
// instance index the spot's matrix). Rust: scene::SpotShadowPass.

#import common::bindings
#import common::terrain

@vertex
fn vs_main(@builtin(vertex_index) vertex_index: u32, @builtin(instance_index) tile: u32)
    -> @builtin(position) vec4<f32> {
    let p = terrain_position(terrain_grid_index(vertex_index));
    return spot_shadow_matrices[tile] * vec4<f32>(p, 1.0);
}

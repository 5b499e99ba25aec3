// Render pass (depth only): the terrain seen from the sun through the
// orthographic shadow projection. Rust: scene::ShadowMapPass.

#import common::bindings
#import common::terrain

@vertex
fn vs_main(@builtin(vertex_index) vertex_index: u32) -> @builtin(position) vec4<f32> {
    let p = terrain_position(terrain_grid_index(vertex_index));
    return frame.light_from_camera * vec4<f32>(p, 1.0);
}

// Compute pass for --debug froxels, per pixel, after the tone map: one depth
// slice of the froxel grid over the dimmed image. Red grows with the
// number of lights in the froxel's light cluster (log scale, full at the
// list's capacity), green and blue with the fog's extinction at the
// froxel (the opacity of 10 km of it, 1 - exp(-10^4 m sigma_t)); froxel
// edges are drawn dark. Rust: near::Near::encode_debug.

#import common::types
#import common::bindings
#import common::tonemap

@group(1) @binding(0) var<uniform> near: NearParams;
@group(1) @binding(1) var froxel_source: texture_3d<f32>;
@group(1) @binding(2) var<storage, read> light_list_counts: array<u32>;
@group(1) @binding(3) var hdr: texture_2d<f32>;
@group(1) @binding(4) var ldr: texture_storage_2d<rgba8unorm, write>;
@group(1) @binding(5) var<storage, read> exposure_result: ExposureResult;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<u32>(frame.viewport_size);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let image = display_encode(textureLoad(hdr, id.xy, 0).rgb, exposure_result.exposure, frame.tonemap);
    let xy = (vec2<f32>(id.xy) + 0.5) / frame.viewport_size * vec2<f32>(near.froxels.xy);
    let f = vec3<u32>(min(vec2<u32>(xy), near.froxels.xy - 1u), near.debug_slice);
    let sigma_t = textureLoad(froxel_source, f, 0).a;
    let c = f / near.cluster_froxels;
    let count = light_list_counts[(c.z * near.clusters.y + c.y) * near.clusters.x + c.x];
    let lights = log2(1.0 + f32(count)) / log2(1.0 + f32(near.light_capacity));
    let fog = 1.0 - exp(-1.0e4 * sigma_t);
    var colour = 0.25 * image + 0.75 * vec3<f32>(lights, fog, fog);
    // The froxel's edges: within one pixel of a froxel boundary.
    let pixels_per_froxel = frame.viewport_size / vec2<f32>(near.froxels.xy);
    let edge = fract(xy) * pixels_per_froxel;
    if any(edge < vec2<f32>(1.0)) {
        colour *= 0.5;
    }
    textureStore(ldr, id.xy, vec4<f32>(colour, 1.0));
}

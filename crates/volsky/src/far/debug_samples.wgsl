// Compute pass for --debug epipolar, per epipolar sample, after
// debug_pixels: a dot at each sample's pixel, green where ray-marched from the
// initial spacing, red where refinement added it (at a depth break, or at a
// break of in-scattering between marched neighbours), blue where
// interpolated. Interpolated dots trace the slices. Rust: far::Far::encode_debug.

#import common::types
#import common::epipolar
#import common::sample_source

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var epipolar_coordinates: texture_2d<f32>;
@group(1) @binding(2) var interpolation_source: texture_2d<u32>;
@group(1) @binding(3) var ldr: texture_storage_2d<rgba8unorm, write>;
@group(1) @binding(4) var inscatter_marks: texture_2d<u32>;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let k = id.x;
    let slice = id.y;
    if k >= far.samples_per_slice || slice >= far.slices {
        return;
    }
    let coords = textureLoad(epipolar_coordinates, vec2<u32>(k, slice), 0);
    let kind = sample_source(interpolation_source, inscatter_marks, k, slice).z;
    if !is_valid_sample(coords) || kind == KIND_INVALID {
        return;
    }
    let colours = array<vec3<f32>, 4>(
        vec3<f32>(0.0), vec3<f32>(0.1, 1.0, 0.2), vec3<f32>(1.0, 0.15, 0.1), vec3<f32>(0.25, 0.45, 1.0));
    let pixel = min(vec2<u32>(coords.xy), vec2<u32>(far.screen_size) - 1u);
    textureStore(ldr, pixel, vec4<f32>(colours[kind], 1.0));
}

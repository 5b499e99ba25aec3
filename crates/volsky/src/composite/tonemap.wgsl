// Compute pass: the display image from linear radiance at the frame's
// exposure: tone curve, sRGB. Rust: composite::Composite; twin:
// reference::render::ReferenceImage::to_ldr.

#import common::types
#import common::bindings
#import common::tonemap

@group(1) @binding(0) var hdr: texture_2d<f32>;
@group(1) @binding(1) var<storage, read> exposure_result: ExposureResult;
@group(1) @binding(2) var ldr: texture_storage_2d<rgba8unorm, write>;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<u32>(frame.viewport_size);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let radiance = textureLoad(hdr, id.xy, 0).rgb;
    textureStore(ldr, id.xy, vec4<f32>(display_encode(radiance, exposure_result.exposure, frame.tonemap), 1.0));
}

// Compute pass for --debug epipolar and --debug tree, per pixel, after the
// composite: epipolar dims the image and paints fallback pixels yellow; tree
// colours each pixel by how coarse a tree level decided its rays' visibility
// (red: the PCF at the leaves, through green, to blue: the root), grey where
// no tree step was taken. Rust: far::Far::encode_debug.

#import common::types
#import common::math
#import common::bindings
#import common::tonemap

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var hdr: texture_2d<f32>;
@group(1) @binding(2) var inscatter: texture_2d<f32>;
@group(1) @binding(3) var transmittance: texture_2d<f32>;
@group(1) @binding(4) var ldr: texture_storage_2d<rgba8unorm, write>;
@group(1) @binding(5) var<storage, read> exposure_result: ExposureResult;

fn level_colour(t: f32) -> vec3<f32> {
    let red = vec3<f32>(0.9, 0.1, 0.05);
    let green = vec3<f32>(0.1, 0.85, 0.2);
    let blue = vec3<f32>(0.15, 0.35, 1.0);
    return select(mix(green, blue, 2.0 * t - 1.0), mix(red, green, 2.0 * t), t < 0.5);
}

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<u32>(far.screen_size);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let image = display_encode(textureLoad(hdr, id.xy, 0).rgb, exposure_result.exposure, frame.tonemap);
    let fallback = textureLoad(transmittance, id.xy, 0).a > 1.5;
    var colour = image * 0.35;
    if far.debug_view == 1u {
        if fallback {
            colour = vec3<f32>(1.0, 0.85, 0.0);
        }
    } else {
        let level = textureLoad(inscatter, id.xy, 0).a;
        let image_luminance = luminance(image);
        if fallback || level < 0.0 {
            colour = vec3<f32>(0.25 + 0.5 * image_luminance);
        } else {
            colour = level_colour(clamp(level, 0.0, 1.0)) * (0.55 + 0.45 * image_luminance);
        }
    }
    textureStore(ldr, id.xy, vec4<f32>(colour, 1.0));
}

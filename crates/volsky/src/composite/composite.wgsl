// Compute pass: out = scene * T + L, the sun disk behind sky pixels, then
// exposure, tone curve and sRGB. Writes linear radiance (hdr) and the display
// image (ldr). Rust: composite::Composite.

#import common::types
#import common::math
#import common::atmosphere
#import common::bindings
#import common::ray
#import common::tonemap

@group(1) @binding(0) var scene_color: texture_2d<f32>;
@group(1) @binding(1) var scene_distance: texture_2d<f32>;
@group(1) @binding(2) var inscatter: texture_2d<f32>;
@group(1) @binding(3) var transmittance: texture_2d<f32>;
@group(1) @binding(4) var hdr: texture_storage_2d<rgba32float, write>;
@group(1) @binding(5) var ldr: texture_storage_2d<rgba8unorm, write>;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<u32>(frame.viewport_size);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    var scene = textureLoad(scene_color, id.xy, 0).rgb;
    if textureLoad(scene_distance, id.xy, 0).x <= 0.0 {
        let dir = camera_ray_direction(frame, vec2<f32>(id.xy) + 0.5);
        scene = sun_disk_radiance(atmosphere, dot(dir, frame.sun_direction));
    }
    let radiance = scene * textureLoad(transmittance, id.xy, 0).rgb + textureLoad(inscatter, id.xy, 0).rgb;
    textureStore(hdr, id.xy, vec4<f32>(radiance, 1.0));
    textureStore(ldr, id.xy, vec4<f32>(display_encode(radiance, frame.exposure, frame.tonemap), 1.0));
}

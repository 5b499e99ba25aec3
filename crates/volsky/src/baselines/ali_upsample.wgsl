// Compute pass: the ali2016 baseline's joint bilateral upsampling (Kopf et
// al. 2007, guided by depth). Each full-resolution pixel blends the four
// low-resolution texels around it with bilinear weights times a range
// weight on the log ratio of their rays' lengths in the atmosphere to its
// own, exp(-(ln ratio / ALI_BILATERAL_SIGMA)^2), so that a pixel takes its
// in-scattering from texels on its own side of a depth edge. Where every
// range weight is negligible (a thin object no texel marched), the texel
// whose length is nearest its own stands alone. Without media the
// transmittance is exact per pixel from the optical depth table (shadows
// do not change it), as the far level's unwarp takes it; through fog it is
// upsampled with the in-scattering, from the march's. Rust:
// baselines::ali::Ali.

#import common::bindings
#import common::ray
#import common::ali
#import common::table_count

@group(1) @binding(0) var<uniform> ali: AliParams;
@group(1) @binding(1) var scene_distance: texture_2d<f32>;
@group(1) @binding(2) var low_inscatter: texture_2d<f32>;
@group(1) @binding(3) var low_transmittance: texture_2d<f32>;
@group(1) @binding(4) var inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(5) var transmittance: texture_storage_2d<rgba32float, write>;

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    ali_upsample_pixel(id);
    add_table_reads(local_index);
}

fn ali_upsample_pixel(id: vec3<u32>) {
    let size = vec2<u32>(frame.viewport_size);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let ray = get_pixel_ray(atmosphere, frame, id.xy, textureLoad(scene_distance, id.xy, 0).x);
    let ray_length = max(ray.t_end - ray.t_start, 0.0);
    // The pixel's position in the low-resolution grid, whose texel i holds
    // the ray of pixel i * subsample + subsample / 2 (ali_block_centre).
    let f = f32(ali.subsample);
    let u = (vec2<f32>(id.xy) - f32(ali.subsample / 2u)) / f;
    let u0 = floor(u);
    let w1 = u - u0;
    let hi = vec2<i32>(ali.size) - 1;
    var l = vec3<f32>(0.0);
    var t_low = vec3<f32>(0.0);
    var total = 0.0;
    var nearest = vec3<f32>(0.0);
    var nearest_t = vec3<f32>(1.0);
    var nearest_ratio = 3.0e38;
    for (var j = 0; j < 4; j += 1) {
        let o = vec2<i32>(j & 1, j >> 1u);
        let texel = vec2<u32>(clamp(vec2<i32>(u0) + o, vec2<i32>(0), hi));
        let bilinear = select(1.0 - w1.x, w1.x, o.x == 1) * select(1.0 - w1.y, w1.y, o.y == 1);
        let s = textureLoad(low_inscatter, texel, 0);
        let ratio = abs(log(max(s.a, 1e-3) / max(ray_length, 1e-3)));
        let w = bilinear * exp(-(ratio * ratio) / (ALI_BILATERAL_SIGMA * ALI_BILATERAL_SIGMA));
        let st = textureLoad(low_transmittance, texel, 0).rgb;
        l += w * s.rgb;
        t_low += w * st;
        total += w;
        if ratio < nearest_ratio {
            nearest_ratio = ratio;
            nearest = s.rgb;
            nearest_t = st;
        }
    }
    let weighted = total > ALI_MIN_TOTAL_WEIGHT;
    let blended = select(nearest, l / max(total, 1e-30), weighted);
    var t = get_far_ray_transmittance(atmosphere, optical_depth_lut, frame.planet_center, ray.dir, ray.t_start,
        ray.t_end);
    if media.present != 0u {
        t = select(nearest_t, t_low / max(total, 1e-30), weighted);
    }
    textureStore(inscatter, id.xy, vec4<f32>(blended, 1.0));
    textureStore(transmittance, id.xy, vec4<f32>(t, 1.0));
}

// Sun shadow-map visibility. Twin: reference::shadow.

#import common::types

// Shadow-map coordinates of camera-relative point p: texel coordinates (uv
// times the map size), biased light-space depth, and 1 if p is inside the map.
fn shadow_map_coords(frame: FrameParams, p: vec3<f32>) -> vec4<f32> {
    let clip = frame.light_from_camera * vec4<f32>(p, 1.0);
    let uv = vec2<f32>(clip.x * 0.5 + 0.5, 0.5 - clip.y * 0.5);
    let inside = all(uv >= vec2<f32>(0.0)) && all(uv <= vec2<f32>(1.0));
    let depth = clamp(clip.z, 0.0, 1.0) - frame.shadow_bias;
    return vec4<f32>(uv * f32(frame.shadow_map_size), depth, select(0.0, 1.0, inside));
}

// Fraction of the sun visible at camera-relative point p according to the
// orthographic shadow map: 2x2 percentage-closer filtering with bilinear
// weights. Points outside the map are lit (nothing casts shadow there).
fn shadow_map_visibility(shadow_map: texture_depth_2d, frame: FrameParams, p: vec3<f32>) -> f32 {
    let c = shadow_map_coords(frame, p);
    if c.w == 0.0 {
        return 1.0;
    }
    return shadow_map_pcf(shadow_map, frame.shadow_map_size, c.xy, c.z);
}

// shadow_map_visibility with the texels it reads: (visibility, texels),
// 4 texels inside the map and none outside. Brute force's per-step test
// (common::brute_shadow) and engelhardt2010's behind a near level
// (common::far_march) count their fetches with it.
fn shadow_map_visibility_counted(shadow_map: texture_depth_2d, frame: FrameParams, p: vec3<f32>) -> vec2<f32> {
    let c = shadow_map_coords(frame, p);
    if c.w == 0.0 {
        return vec2<f32>(1.0, 0.0);
    }
    return vec2<f32>(shadow_map_pcf(shadow_map, frame.shadow_map_size, c.xy, c.z), 4.0);
}

// The 2x2 texels around texel coordinates x (uv times the map size), clamped
// to an n x n map, and the bilinear weights between them: the footprint of
// shadow_map_pcf and shadow_map_bilinear_depth.
struct ShadowTexels {
    a: vec2<u32>,
    b: vec2<u32>,
    f: vec2<f32>,
}

fn shadow_map_texels(n: u32, texel: vec2<f32>) -> ShadowTexels {
    let x = texel - 0.5;
    let i0 = vec2<i32>(floor(x));
    let hi = i32(n) - 1;
    return ShadowTexels(vec2<u32>(clamp(i0, vec2<i32>(0), vec2<i32>(hi))),
        vec2<u32>(clamp(i0 + 1, vec2<i32>(0), vec2<i32>(hi))), x - floor(x));
}

// 2x2 percentage-closer filter at texel coordinates x (uv times the map size)
// for a biased light-space depth: bilinear weights over the four lit/shadowed
// verdicts. Twin: reference::shadow::shadow_map_pcf.
fn shadow_map_pcf(shadow_map: texture_depth_2d, n: u32, texel: vec2<f32>, depth: f32) -> f32 {
    let t = shadow_map_texels(n, texel);
    let a = t.a;
    let b = t.b;
    let f = t.f;
    let l00 = select(0.0, 1.0, depth <= textureLoad(shadow_map, vec2<u32>(a.x, a.y), 0));
    let l10 = select(0.0, 1.0, depth <= textureLoad(shadow_map, vec2<u32>(b.x, a.y), 0));
    let l01 = select(0.0, 1.0, depth <= textureLoad(shadow_map, vec2<u32>(a.x, b.y), 0));
    let l11 = select(0.0, 1.0, depth <= textureLoad(shadow_map, vec2<u32>(b.x, b.y), 0));
    return mix(mix(l00, l10, f.x), mix(l01, l11, f.x), f.y);
}

// The map's depth at texel coordinates x, filtered bilinearly over the same
// 2x2 texels: the chen2011 baseline's rectified map samples it
// (far/minmax_tree.wgsl).
fn shadow_map_bilinear_depth(shadow_map: texture_depth_2d, n: u32, texel: vec2<f32>) -> f32 {
    let t = shadow_map_texels(n, texel);
    let a = t.a;
    let b = t.b;
    let f = t.f;
    let d00 = textureLoad(shadow_map, vec2<u32>(a.x, a.y), 0);
    let d10 = textureLoad(shadow_map, vec2<u32>(b.x, a.y), 0);
    let d01 = textureLoad(shadow_map, vec2<u32>(a.x, b.y), 0);
    let d11 = textureLoad(shadow_map, vec2<u32>(b.x, b.y), 0);
    return mix(mix(d00, d10, f.x), mix(d01, d11, f.x), f.y);
}

// The ali2016 baseline's soft sun visibility: four 2x2 PCF lookups at
// (+-r, +-r) texels around the point (r = ALI_SOFT_SHADOW_OFFSET_TEXELS),
// averaged, a tent filter 2 (r + 1) texels wide in place of brute force's
// bilinear 2x2 (Ali et al. 2016 soften the shadow map by filtering before
// the low-resolution march). Defines common::single_scattering's
// light_visibility hook, with the texels it reads counted
// (common::fetch_count). Built on shadow_map_pcf, whose twin is
// reference::shadow::shadow_map_pcf.

#import common::bindings
#import common::shadow
#import common::fetch_count

fn light_visibility(p: vec3<f32>) -> f32 {
    let c = shadow_map_coords(frame, p);
    if c.w == 0.0 {
        return 1.0;
    }
    fetches += 16u;
    let r = ALI_SOFT_SHADOW_OFFSET_TEXELS;
    let n = frame.shadow_map_size;
    return 0.25 * (shadow_map_pcf(shadow_map, n, c.xy + vec2<f32>(-r, -r), c.z)
        + shadow_map_pcf(shadow_map, n, c.xy + vec2<f32>(r, -r), c.z)
        + shadow_map_pcf(shadow_map, n, c.xy + vec2<f32>(-r, r), c.z)
        + shadow_map_pcf(shadow_map, n, c.xy + vec2<f32>(r, r), c.z));
}

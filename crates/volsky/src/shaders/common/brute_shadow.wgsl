// Brute force's sun visibility, the shadow map's 2x2 PCF at every step,
// with the texels it reads counted (common::fetch_count). The brute-force
// entry files import it: it defines common::single_scattering's and
// common::media_scattering's light_visibility hook. Twin:
// reference::shadow::shadow_map_visibility.

#import common::bindings
#import common::shadow
#import common::fetch_count

fn light_visibility(p: vec3<f32>) -> f32 {
    let v = shadow_map_visibility_counted(shadow_map, frame, p);
    fetches += u32(v.y);
    return v.x;
}

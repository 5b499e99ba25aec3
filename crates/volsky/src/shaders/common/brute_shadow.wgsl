// Brute force's sun visibility, the shadow map's 2x2 PCF at every step,
// with the texels it reads counted (common::fetch_count). The brute-force
// entry files import it: it defines common::single_scattering's and
// common::media_scattering's light_visibility hook. Twin:
// reference::shadow::shadow_map_visibility.

#import common::bindings
#import common::shadow
#import common::fetch_count

fn light_visibility(p: vec3<f32>) -> f32 {
    let c = shadow_map_coords(frame, p);
    if c.w == 0.0 {
        return 1.0;
    }
    fetches += 4u;
    return shadow_map_pcf(shadow_map, frame.shadow_map_size, c.xy, c.z);
}

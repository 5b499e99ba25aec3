// Brute force's sun visibility, the shadow map's 2x2 PCF at every step,
// and the count of the texels it reads, summed per workgroup for the
// work counts that benchmarks report beside times. The brute-force entry
// files import it: it defines common::single_scattering's and
// common::media_scattering's light_visibility hook. Twin:
// reference::shadow::shadow_map_visibility.

#import common::bindings
#import common::shadow

// This invocation's shadow-map texel reads.
var<private> fetches: u32;
var<workgroup> group_fetches: atomic<u32>;

fn light_visibility(p: vec3<f32>) -> f32 {
    let c = shadow_map_coords(frame, p);
    if c.w == 0.0 {
        return 1.0;
    }
    fetches += 4u;
    return shadow_map_pcf(shadow_map, frame.shadow_map_size, c.xy, c.z);
}

// The workgroup's fetches, after every invocation's march (every
// invocation calls it; the caller stores or adds the sum once).
fn workgroup_fetch_sum() -> u32 {
    // At most 64 pixels x 4096 steps x 4 texels per workgroup: a u32 holds it.
    atomicAdd(&group_fetches, fetches);
    workgroupBarrier();
    return atomicLoad(&group_fetches);
}

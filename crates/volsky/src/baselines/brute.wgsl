// Compute pass: brute-force volumetric light. Per pixel, march from the
// camera to the scene surface (or out of the atmosphere) in frame.steps equal
// steps, testing the shadow map at every step. Writes in-scattered radiance
// and transmittance for the composite, and per workgroup the shadow-map
// texels its pixels read (4 per PCF inside the map), for the work counts
// that benchmarks report beside times. Rust: baselines::brute.

#import common::bindings
#import common::ray
#import common::shadow
#import common::single_scattering

@group(1) @binding(0) var scene_distance: texture_2d<f32>;
@group(1) @binding(1) var inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(2) var transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(3) var<storage, read_write> workgroup_fetches: array<u32>;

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

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let size = vec2<u32>(frame.viewport_size);
    if id.x < size.x && id.y < size.y {
        let dir = camera_ray_direction(frame, vec2<f32>(id.xy) + 0.5);
        let seg = get_ray_segment(atmosphere, frame.planet_center, vec3<f32>(0.0), dir);
        let surface = textureLoad(scene_distance, id.xy, 0).x;
        var t_end = seg.t_end;
        if surface > 0.0 {
            t_end = surface;
        }
        let s = integrate_single_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut, frame.planet_center,
            frame.sun_direction, vec3<f32>(0.0), dir, seg.t_start, t_end, frame.steps);
        textureStore(inscatter, id.xy, vec4<f32>(s.inscatter, 1.0));
        textureStore(transmittance, id.xy, vec4<f32>(s.transmittance, 1.0));
    }
    // At most 64 pixels x 4096 steps x 4 texels per workgroup: a u32 holds it.
    atomicAdd(&group_fetches, fetches);
    workgroupBarrier();
    if lid == 0u {
        workgroup_fetches[wid.y * groups.x + wid.x] = atomicLoad(&group_fetches);
    }
}

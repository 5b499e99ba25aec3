// Compute pass: brute-force volumetric light. Per pixel, march from the
// camera to the scene surface (or out of the atmosphere) in frame.steps equal
// steps, testing the shadow map at every step, through the air and, where
// the scene has any, the fog and local lights (common::media_scattering;
// without them the plain march, unchanged; through media, the first
// frame.brute_chunk_steps steps, and brute_continue the rest). Writes in-scattered radiance
// and transmittance for the composite, and per workgroup the shadow-map
// texels its pixels read (4 per PCF inside the map), for the work counts
// that benchmarks report beside times. Rust: baselines::brute.

#import common::bindings
#import common::ray
#import common::shadow
#import common::brute_shadow
#import common::single_scattering
#import common::media_scattering
#import common::march_chunk
#import common::table_count

@group(1) @binding(0) var scene_distance: texture_2d<f32>;
@group(1) @binding(1) var inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(2) var transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(3) var<storage, read_write> workgroup_fetches: array<u32>;

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    brute_pixel(id, lid, wid, groups);
    add_table_reads(lid);
}

fn brute_pixel(id: vec3<u32>, lid: u32, wid: vec3<u32>, groups: vec3<u32>) {
    let size = vec2<u32>(frame.viewport_size);
    if id.x < size.x && id.y < size.y {
        let ray = get_pixel_ray(atmosphere, frame, id.xy, textureLoad(scene_distance, id.xy, 0).x);
        var s: Scattering;
        // transmittance.a: the steps marched so far, where brute_continue
        // picks up; 1 without media (one chunk).
        var marched = 1.0;
        if media.present != 0u {
            let c = march_media_chunk(ray, 0u, Scattering(vec3<f32>(0.0), vec3<f32>(1.0)));
            s = c.s;
            marched = f32(c.end);
        } else {
            s = integrate_single_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut,
                frame.planet_center, frame.sun_direction, vec3<f32>(0.0), ray.dir, ray.t_start, ray.t_end, frame.steps);
        }
        textureStore(inscatter, id.xy, vec4<f32>(s.inscatter, 1.0));
        textureStore(transmittance, id.xy, vec4<f32>(s.transmittance, marched));
    }
    let n = workgroup_fetch_sum();
    if lid == 0u {
        workgroup_fetches[wid.y * groups.x + wid.x] = n;
    }
}

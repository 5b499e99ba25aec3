// Compute pass: the next chunk of brute force's march through media
// (frame.brute_chunk_steps steps; constants::BRUTE_CHUNK_LOOP_BUDGET says
// why a march is split). Each pixel reads the march so far (in-scattering,
// transmittance, and in transmittance.a the steps marched), continues it,
// and writes it to the other pair of targets; brute.wgsl marched the first
// chunk. Adds its shadow-map texels to its workgroup's count. Rust:
// baselines::brute.

#import common::bindings
#import common::ray
#import common::brute_shadow
#import common::media_scattering
#import common::march_chunk
#import common::table_count

@group(1) @binding(0) var scene_distance: texture_2d<f32>;
@group(1) @binding(1) var inscatter_in: texture_2d<f32>;
@group(1) @binding(2) var transmittance_in: texture_2d<f32>;
@group(1) @binding(3) var inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(4) var transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(5) var<storage, read_write> workgroup_fetches: array<u32>;

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    brute_continue_pixel(id, lid, wid, groups);
    add_table_reads(lid);
}

fn brute_continue_pixel(id: vec3<u32>, lid: u32, wid: vec3<u32>, groups: vec3<u32>) {
    let size = vec2<u32>(frame.viewport_size);
    if id.x < size.x && id.y < size.y {
        let ray = get_pixel_ray(atmosphere, frame, id.xy, textureLoad(scene_distance, id.xy, 0).x);
        let l = textureLoad(inscatter_in, id.xy, 0);
        let t = textureLoad(transmittance_in, id.xy, 0);
        let c = march_media_chunk(ray, u32(t.a), Scattering(l.rgb, t.rgb));
        textureStore(inscatter, id.xy, vec4<f32>(c.s.inscatter, 1.0));
        textureStore(transmittance, id.xy, vec4<f32>(c.s.transmittance, f32(c.end)));
    }
    let n = workgroup_fetch_sum();
    if lid == 0u {
        let slot = wid.y * groups.x + wid.x;
        workgroup_fetches[slot] = workgroup_fetches[slot] + n;
    }
}

// Compute pass: the next chunk of the ali2016 baseline's low-resolution
// march through media (frame.brute_chunk_steps steps, as brute_continue:
// constants::BRUTE_CHUNK_LOOP_BUDGET says why a march is split). Each texel
// reads the march so far (in-scattering with the ray's length in alpha,
// transmittance with the steps marched in alpha), continues it, and writes
// it to the other pair of low-resolution targets. Adds its shadow-map texels
// to its workgroup's count. Rust: baselines::ali::Ali.

#import common::bindings
#import common::ray
#import common::soft_shadow
#import common::media_scattering
#import common::march_chunk
#import common::ali
#import common::table_count

@group(1) @binding(0) var<uniform> ali: AliParams;
@group(1) @binding(1) var scene_distance: texture_2d<f32>;
@group(1) @binding(2) var inscatter_in: texture_2d<f32>;
@group(1) @binding(3) var transmittance_in: texture_2d<f32>;
@group(1) @binding(4) var low_inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(5) var low_transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(6) var<storage, read_write> workgroup_fetches: array<u32>;

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    ali_continue_pixel(id, lid, wid, groups);
    add_table_reads(lid);
}

fn ali_continue_pixel(id: vec3<u32>, lid: u32, wid: vec3<u32>, groups: vec3<u32>) {
    if id.x < ali.size.x && id.y < ali.size.y {
        let at = ali_block_centre(ali, id.xy, vec2<u32>(frame.viewport_size));
        let ray = get_pixel_ray(atmosphere, frame, at, textureLoad(scene_distance, at, 0).x);
        let l = textureLoad(inscatter_in, id.xy, 0);
        let t = textureLoad(transmittance_in, id.xy, 0);
        let c = march_media_chunk(ray, u32(t.a), Scattering(l.rgb, t.rgb));
        textureStore(low_inscatter, id.xy, vec4<f32>(c.s.inscatter, l.a));
        textureStore(low_transmittance, id.xy, vec4<f32>(c.s.transmittance, f32(c.end)));
    }
    let n = workgroup_fetch_sum();
    if lid == 0u {
        let slot = wid.y * groups.x + wid.x;
        workgroup_fetches[slot] = workgroup_fetches[slot] + n;
    }
}

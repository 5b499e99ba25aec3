// Compute pass: the ali2016 baseline's march at low resolution. Each texel
// of an (output / ali.subsample) grid marches the ray of the full-resolution
// pixel at the centre of its block, to that pixel's surface or out of the
// atmosphere, with frame.steps equal steps and the soft visibility of
// common::soft_shadow at each (brute force's integrator otherwise: through
// the scene's fog and lights where it has any, the first
// frame.brute_chunk_steps steps, and ali_continue the rest). Writes its
// in-scattering, with in alpha the ray's length in the atmosphere, which
// guides ali_upsample's bilateral weights, and its transmittance, with in
// alpha the steps marched. Rust: baselines::ali::Ali.

#import common::bindings
#import common::ray
#import common::soft_shadow
#import common::single_scattering
#import common::media_scattering
#import common::march_chunk
#import common::ali
#import common::table_count

@group(1) @binding(0) var<uniform> ali: AliParams;
@group(1) @binding(1) var scene_distance: texture_2d<f32>;
@group(1) @binding(2) var low_inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(3) var low_transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(4) var<storage, read_write> workgroup_fetches: array<u32>;

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    ali_march_pixel(id, lid, wid, groups);
    add_table_reads(lid);
}

fn ali_march_pixel(id: vec3<u32>, lid: u32, wid: vec3<u32>, groups: vec3<u32>) {
    if id.x < ali.size.x && id.y < ali.size.y {
        let at = ali_block_centre(ali, id.xy, vec2<u32>(frame.viewport_size));
        let ray = get_pixel_ray(atmosphere, frame, at, textureLoad(scene_distance, at, 0).x);
        var s: Scattering;
        var marched = f32(frame.steps);
        if media.present != 0u {
            let c = march_media_chunk(ray, 0u, Scattering(vec3<f32>(0.0), vec3<f32>(1.0)));
            s = c.s;
            marched = f32(c.end);
        } else {
            s = integrate_single_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut,
                frame.planet_center, frame.sun_direction, vec3<f32>(0.0), ray.dir, ray.t_start, ray.t_end,
                frame.steps);
        }
        textureStore(low_inscatter, id.xy, vec4<f32>(s.inscatter, max(ray.t_end - ray.t_start, 0.0)));
        textureStore(low_transmittance, id.xy, vec4<f32>(s.transmittance, marched));
    }
    let n = workgroup_fetch_sum();
    if lid == 0u {
        workgroup_fetches[wid.y * groups.x + wid.x] = n;
    }
}

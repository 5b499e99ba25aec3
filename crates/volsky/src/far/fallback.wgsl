// Compute pass (indirect, after fallback_args): every pixel that the unwarp
// put on the fallback list (too little bilateral weight, near the planet's
// horizon, or neighbours that disagree) marches its own ray with growing
// steps, its visibility from the min-max tree of the nearer of the two
// slices around it, and overwrites the unwarp's placeholder. The pixel's
// shadow-map line lies between those two slices' lines, a fraction of a
// slice's spacing from the nearer one; at 1080p (default view) this read
// 0.34 million texels where the PCF at each step's middle read 4.0
// million, and the mean FLIP went from 0.00285 to 0.00282. A pass of its
// own so that the unwarp, run for every pixel, carries none of the march's
// code. In the engelhardt2010 baseline's pipeline (FAR_PER_STEP, as in
// march.wgsl) the pixel marches brute force's ray instead. Rust: far::Far.

#import common::types
#import common::bindings
#import common::ray
#import common::epipolar
#import common::minmax
#import common::tree_walk
#import common::far_march
#import common::brute_shadow
#import common::single_scattering
#import common::table_count

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var scene_distance: texture_2d<f32>;
@group(1) @binding(2) var<storage, read> fallback_list: array<u32>;
@group(1) @binding(3) var inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(4) var transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(5) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;
// The fallback walks the nearer slice's tree (shadow_lines, minmax_tree),
// whose validity slice_records holds.
@group(1) @binding(6) var<storage, read> shadow_lines: array<ShadowLine>;
@group(1) @binding(7) var minmax_tree: texture_2d<f32>;
@group(1) @binding(8) var<storage, read> slice_records: array<SliceRecord>;

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(MARCH_WORKGROUP_SIZE, 1, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    fallback_pixel(id, groups);
    add_table_reads(local_index);
}

fn fallback_pixel(id: vec3<u32>, groups: vec3<u32>) {
    let index = id.y * groups.x * MARCH_WORKGROUP_SIZE + id.x;
    if index >= atomicLoad(&counters[COUNTER_FALLBACK_PIXELS]) {
        return;
    }
    let width = u32(far.screen_size.x);
    let at = vec2<u32>(fallback_list[index] % width, fallback_list[index] / width);
    let dir = camera_ray_direction(frame, vec2<f32>(at) + 0.5);
    let extent = far_ray_extent(atmosphere, frame.planet_center, dir, far.start_distance,
        textureLoad(scene_distance, at, 0).x);
    var counts = tree_counters();
    // The nearer valid slice of the two around the pixel: its tree stands in
    // for the pixel's own line, which lies between theirs.
    let s = pixel_slice_coordinate(far, vec2<f32>(at) + 0.5);
    let s0 = floor(s);
    let n = f32(far.slices);
    let i0 = u32(s0 - floor(s0 / n) * n) % far.slices;
    let i1 = (i0 + 1u) % far.slices;
    var nearest = select(i0, i1, s - s0 > 0.5);
    if slice_records[nearest].valid == 0u {
        nearest = select(i1, i0, s - s0 > 0.5);
    }
    var r: Scattering;
    if FAR_PER_STEP && !FAR_BEHIND_NEAR {
        r = integrate_single_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut, frame.planet_center,
            frame.sun_direction, vec3<f32>(0.0), dir, extent.x, extent.y, frame.steps);
        counts.shadow_map_fetches = fetches;
    } else {
        r = integrate_far(dir, extent.x, extent.y, slice_tree(far, shadow_lines[nearest], nearest), minmax_tree,
            far_march_steps(far), far.fog, &counts);
    }
    // Alphas for the debug views: no tree level, and 2 for a fallback pixel.
    textureStore(inscatter, at, vec4<f32>(r.inscatter, -1.0));
    textureStore(transmittance, at, vec4<f32>(r.transmittance, 2.0));
    atomicAdd(&counters[COUNTER_SHADOW_MAP_FETCHES], counts.shadow_map_fetches);
    atomicAdd(&counters[COUNTER_FALLBACK_FETCHES], counts.shadow_map_fetches);
    atomicAdd(&counters[COUNTER_TREE_NODES_VISITED], counts.nodes_visited);
    atomicAdd(&counters[COUNTER_FALLBACK_TREE_NODES], counts.nodes_visited);
}

// Compute pass for tests (indirect, like the march): walks the same steps as
// the march for every marked sample and compares, at every step inside the
// shadow map, the min-max tree's visibility with the per-step PCF test.
// Counts checked steps, mismatches and steps a tree node decided.
// Rust: far::Far::check_tree.

#import common::types
#import common::math
#import common::atmosphere
#import common::bindings
#import common::ray
#import common::shadow
#import common::minmax
#import common::scattering
#import common::far_march
#import common::marked_sample

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var epipolar_coordinates: texture_2d<f32>;
@group(1) @binding(2) var<storage, read> march_list: array<u32>;
@group(1) @binding(3) var<storage, read> shadow_lines: array<ShadowLine>;
@group(1) @binding(4) var<storage, read> minmax_tree: array<vec2<f32>>;
@group(1) @binding(5) var<storage, read> counters: array<u32, FAR_COUNTERS>;
@group(1) @binding(6) var<storage, read_write> check: array<atomic<u32>, 4>;

@compute @workgroup_size(MARCH_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= counters[COUNTER_RAY_MARCHED] {
        return;
    }
    let m = marked_sample(march_list[id.x]);
    let span = m.t_end - m.t_start;
    var cache: NodeCache;
    cache.valid = false;
    var counts = tree_counters();
    var checked = 0u;
    var mismatched = 0u;
    var decided = 0u;
    for (var i = 0u; i < far.far_steps && span > 0.0; i += 1u) {
        let t0 = m.t_start + far_step_boundary(i, far.far_steps, span);
        let t1 = m.t_start + far_step_boundary(i + 1u, far.far_steps, span);
        let c = shadow_map_coords(frame, m.dir * (0.5 * (t0 + t1)));
        if c.w == 0.0 {
            continue;
        }
        let fetches = counts.shadow_map_fetches;
        let v_tree = tree_visibility(m.slice, c.xy, c.z, &cache, &counts);
        let v_step = shadow_map_pcf(shadow_map, frame.shadow_map_size, c.xy, c.z);
        checked += 1u;
        mismatched += select(0u, 1u, v_tree != v_step);
        decided += select(0u, 1u, counts.shadow_map_fetches == fetches);
    }
    atomicAdd(&check[0], checked);
    atomicAdd(&check[1], mismatched);
    atomicAdd(&check[2], decided);
}

// Compute pass for tests (over the whole march list, both batches): walks the same steps as
// the march for every marked sample and compares, at every step that crosses
// the tree's line, the tree's lit fraction (tree_lit_fraction) with the PCF
// fetched at every leaf the step crosses (per_leaf_lit_fraction). Counts
// checked steps, mismatches and steps decided without a fetch. In the
// chen2011 baseline's pipeline (FAR_RECTIFIED) the reference at each leaf is
// the direct test against the rectified map (the leaf's depth, as
// rectified_lit_fraction), and the steps are the march's equal ones.
// Rust: far::Far::check_tree.

#import common::types
#import common::bindings
#import common::shadow
#import common::minmax
#import common::tree_walk
#import common::far_march
#import common::marked_sample

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var epipolar_coordinates: texture_2d<f32>;
@group(1) @binding(2) var<storage, read> march_list: array<u32>;
@group(1) @binding(3) var<storage, read> shadow_lines: array<ShadowLine>;
@group(1) @binding(4) var minmax_tree: texture_2d<f32>;
@group(1) @binding(5) var<storage, read> counters: array<u32, FAR_COUNTERS>;
@group(1) @binding(6) var<storage, read_write> check: array<atomic<u32>, 4>;

// The brute-force twin of tree_lit_fraction: the PCF at the middle of the
// section's stretch over every leaf it crosses, weighted by its length.
// Twin: far::minmax::per_leaf_lit_fraction.
fn per_leaf_lit_fraction(slice: u32, a: vec3<f32>, b: vec3<f32>) -> f32 {
    let line = shadow_lines[slice];
    let sec = line_section(line, far.tree_leaves, a, b);
    if !sec.valid {
        return 1.0;
    }
    var lit = sec.ds - (sec.hi - sec.lo);
    var c = sec.lo;
    for (var iterations = 0u; c < sec.hi && iterations <= far.tree_leaves; iterations += 1u) {
        let e = min(floor(c) + 1.0, sec.hi);
        let m = 0.5 * (c + e);
        if FAR_RECTIFIED {
            let leaf = min(u32(c), far.tree_leaves - 1u);
            let d = textureLoad(minmax_tree, vec2<u32>(leaf, slice), 0).x;
            lit += rectified_lit_fraction(section_depth(sec, c), section_depth(sec, e), d) * (e - c);
        } else {
            lit += shadow_map_pcf(shadow_map, frame.shadow_map_size, line.origin + line.step * m,
                section_depth(sec, m)) * (e - c);
        }
        c = e;
    }
    return lit / sec.ds;
}

@compute @workgroup_size(MARCH_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= counters[COUNTER_RAY_MARCHED] {
        return;
    }
    let m = marked_sample(far, epipolar_coordinates, march_list[id.x]);
    let span = m.t_end - m.t_start;
    var cache: NodeCache;
    cache.valid = false;
    var counts = tree_counters();
    var checked = 0u;
    var mismatched = 0u;
    var decided = 0u;
    var c0 = shadow_map_coords(frame, m.dir * m.t_start);
    let steps = far_march_steps(far);
    for (var i = 0u; i < steps && span > 0.0; i += 1u) {
        let t1 = m.t_start + far_step_boundary(i + 1u, steps, span);
        let c1 = shadow_map_coords(frame, m.dir * t1);
        let fetches = counts.shadow_map_fetches;
        let v_tree = tree_lit_fraction(slice_tree(far, shadow_lines[m.slice], m.slice), minmax_tree, c0.xyz, c1.xyz,
            &cache, &counts);
        let v_leaves = per_leaf_lit_fraction(m.slice, c0.xyz, c1.xyz);
        // Only steps that touch the map say anything.
        if c0.w != 0.0 || c1.w != 0.0 {
            checked += 1u;
            // The walk sums whole nodes where the brute force sums leaves:
            // the same terms, in another order and grouping.
            mismatched += select(0u, 1u, abs(v_tree - v_leaves) > 1e-4);
            decided += select(0u, 1u, counts.shadow_map_fetches == fetches);
        }
        c0 = c1;
    }
    atomicAdd(&check[0], checked);
    atomicAdd(&check[1], mismatched);
    atomicAdd(&check[2], decided);
}

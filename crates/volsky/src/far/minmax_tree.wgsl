// Compute pass, one workgroup per slice: the slice's line in shadow-map space
// (from the camera's projection O_uv along D_uv towards its exit ray's far
// point, clipped to the map) and the 1D min-max tree over it, all levels in
// one texture: row `slice`, level l's node j at x = level_offset(l) + j.
// Leaves take the min and max over every texel a 2x2 PCF lookup on their
// stretch of line can touch, so traversal stays exact; levels above reduce
// pairs, first in each thread over its run of leaves, then across the
// workgroup in workgroup memory. Only this pass and the finest level of the
// traversal read the shadow map. In the chen2011 baseline's pipeline
// (FAR_RECTIFIED, common::tree_walk) the line is rectified instead, as Chen
// et al. 2011 resample the shadow map into epipolar space: leaf k is the
// map's depth filtered bilinearly at the middle of its stretch (4 texels),
// and its min and max are that one depth. Twin: far::minmax. Rust: far::Far.

#import common::types
#import common::bindings
#import common::ray
#import common::shadow
#import common::epipolar
#import common::minmax
#import common::tree_walk

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var<storage, read_write> shadow_lines: array<ShadowLine>;
@group(1) @binding(2) var minmax_tree: texture_storage_2d<rg32float, write>;
@group(1) @binding(3) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;
@group(1) @binding(4) var<storage, read> slice_records: array<SliceRecord>;

var<workgroup> line_shared: ShadowLine;
// One node per thread, the level being reduced across the workgroup.
var<workgroup> partial: array<vec2<f32>, MINMAX_WORKGROUP_SIZE>;

fn combine(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(min(a.x, b.x), max(a.y, b.y));
}

fn store_node(slice: u32, level: u32, index: u32, node: vec2<f32>) {
    textureStore(minmax_tree, vec2<u32>(level_offset(far.tree_leaves, level) + index, slice), vec4<f32>(node, 0.0, 0.0));
}

// Twin: far::minmax::slice_shadow_line. The line starts LINE_BACK_TEXELS
// before the camera's projection where the map reaches that far.
fn slice_shadow_line(camera: vec2<f32>, far_point: vec2<f32>, size: u32, leaves: u32) -> ShadowLine {
    var dir = far_point - camera;
    if length(dir) < 1e-6 {
        dir = vec2<f32>(1.0, 0.0);
    }
    dir = normalize(dir);
    let n = f32(size);
    let t = screen_ray_interval(vec2<f32>(n), camera, dir);
    let t0 = max(t.x, -LINE_BACK_TEXELS);
    var line: ShadowLine;
    line.origin = camera + dir * t0;
    line.step = dir * ((t.y - t0) / f32(leaves));
    line.valid = select(0u, 1u, t.y > t0);
    return line;
}

@compute @workgroup_size(MINMAX_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let slice = wid.x;
    let leaves = far.tree_leaves;
    if lid.x == 0u {
        let ends = slice_ends_from_record(slice_records[slice]);
        let camera = shadow_map_coords(frame, vec3<f32>(0.0)).xy;
        let exit_dir = camera_ray_direction(frame, ends.exit);
        let far_point = shadow_map_coords(frame, exit_dir * far.far_point_distance).xy;
        var line = slice_shadow_line(camera, far_point, frame.shadow_map_size, leaves);
        if !ends.valid {
            line.valid = 0u;
        }
        shadow_lines[slice] = line;
        line_shared = line;
    }
    let line = workgroupUniformLoad(&line_shared);
    if line.valid == 0u {
        return;
    }
    let hi = i32(frame.shadow_map_size) - 1;
    // Each of the first `busy` threads takes a run of `run` consecutive leaves.
    let run = max(leaves / MINMAX_WORKGROUP_SIZE, 1u);
    let busy = leaves / run;
    let run_levels = countTrailingZeros(run);
    var fetches = 0u;
    if lid.x < busy {
        var nodes: array<vec2<f32>, MAX_TREE_LEAVES_PER_THREAD>;
        if FAR_RECTIFIED {
            for (var i = 0u; i < run; i += 1u) {
                let k = lid.x * run + i;
                let d = shadow_map_bilinear_depth(shadow_map, frame.shadow_map_size,
                    line.origin + line.step * (f32(k) + 0.5));
                fetches += 4u;
                nodes[i] = vec2<f32>(d, d);
                store_node(slice, 0u, k, nodes[i]);
            }
        } else {
            // The previous leaf's texels: consecutive leaves' footprints
            // overlap by about half, and each texel is fetched once per run.
            var previous: array<f32, LEAF_BOX_TEXELS>;
            var previous_lo = vec2<i32>(1);
            var previous_hi = vec2<i32>(0);
            for (var i = 0u; i < run; i += 1u) {
                let k = lid.x * run + i;
                let a = line.origin + line.step * f32(k);
                let b = a + line.step;
                let lo = vec2<i32>(floor(min(a, b) - 0.5 - LEAF_MARGIN_TEXELS));
                let up = vec2<i32>(floor(max(a, b) - 0.5 + LEAF_MARGIN_TEXELS)) + 1;
                let x0 = clamp(lo, vec2<i32>(0), vec2<i32>(hi));
                let x1 = clamp(up, vec2<i32>(0), vec2<i32>(hi));
                let width = x1.x - x0.x + 1;
                // At most LEAF_BOX_TEXELS (tree_leaves keeps leaves short enough).
                let cached = width * (x1.y - x0.y + 1) <= i32(LEAF_BOX_TEXELS);
                var current: array<f32, LEAF_BOX_TEXELS>;
                var node = vec2<f32>(3.0e38, -3.0e38);
                for (var y = x0.y; y <= x1.y; y += 1) {
                    for (var x = x0.x; x <= x1.x; x += 1) {
                        let p = vec2<i32>(x, y);
                        var d: f32;
                        if all(p >= previous_lo) && all(p <= previous_hi) {
                            d = previous[(y - previous_lo.y) * (previous_hi.x - previous_lo.x + 1) + x - previous_lo.x];
                        } else {
                            d = textureLoad(shadow_map, p, 0);
                            fetches += 1u;
                        }
                        if cached {
                            current[(y - x0.y) * width + x - x0.x] = d;
                        }
                        node = vec2<f32>(min(node.x, d), max(node.y, d));
                    }
                }
                previous = current;
                previous_lo = select(vec2<i32>(1), x0, cached);
                previous_hi = select(vec2<i32>(0), x1, cached);
                nodes[i] = node;
                store_node(slice, 0u, k, node);
            }
        }
        // The levels inside the run.
        for (var l = 1u; l <= run_levels; l += 1u) {
            let count = run >> l;
            for (var j = 0u; j < count; j += 1u) {
                nodes[j] = combine(nodes[2u * j], nodes[2u * j + 1u]);
                store_node(slice, l, lid.x * count + j, nodes[j]);
            }
        }
        partial[lid.x] = nodes[0];
    }
    // The levels across runs, halving the busy threads each time.
    for (var l = run_levels + 1u; l <= far.tree_levels; l += 1u) {
        workgroupBarrier();
        let count = leaves >> l;
        var node = vec2<f32>(0.0);
        if lid.x < count {
            node = combine(partial[2u * lid.x], partial[2u * lid.x + 1u]);
        }
        workgroupBarrier();
        if lid.x < count {
            partial[lid.x] = node;
            store_node(slice, l, lid.x, node);
        }
    }
    atomicAdd(&counters[COUNTER_SHADOW_MAP_FETCHES], fetches);
    atomicAdd(&counters[COUNTER_TREE_BUILD_FETCHES], fetches);
}

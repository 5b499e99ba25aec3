// Visible factor culling: traversal of a slice's 1D min-max tree.
// Twin: far::minmax::tree_visibility.
//
// Depends on: types, shadow, and these globals of the entry file:
//   far: FarParams, shadow_lines: array<ShadowLine>, minmax_tree: array<vec2<f32>>,
//   shadow_map (common::bindings).

const LEAF_MARGIN_TEXELS: f32 = 0.01;

// A slice's line in shadow-map texels: leaf k covers origin + [k, k + 1] * step.
struct ShadowLine {
    origin: vec2<f32>,
    step: vec2<f32>,
    valid: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// The last decisive node, reused while samples stay inside it.
struct NodeCache {
    level: u32,
    index: u32,
    min_depth: f32,
    max_depth: f32,
    valid: bool,
}

struct TreeCounters {
    nodes_visited: u32,
    shadow_map_fetches: u32,
    // Sum over decisions of (deciding level + 1), 0 for the PCF: the debug
    // view's "how coarse was the tree's answer".
    level_sum: f32,
    decisions: u32,
}

fn tree_counters() -> TreeCounters {
    return TreeCounters(0u, 0u, 0.0, 0u);
}

// Mean deciding level over the tree's levels + 1, in [0, 1]; -1 if none.
fn mean_decision_level(c: TreeCounters) -> f32 {
    if c.decisions == 0u {
        return -1.0;
    }
    return c.level_sum / f32(c.decisions) / f32(far.tree_levels + 1u);
}

fn level_offset(leaves: u32, level: u32) -> u32 {
    return 2u * leaves - ((2u * leaves) >> level);
}

// 1 if lit by every tap, 0 if shadowed by every tap, -1 if undecided.
fn node_verdict(depth: f32, min_depth: f32, max_depth: f32) -> f32 {
    if depth <= min_depth {
        return 1.0;
    }
    if depth > max_depth {
        return 0.0;
    }
    return -1.0;
}

// Visibility at shadow-map texel coordinates `texel` (inside the map) with
// biased depth `depth`, exactly as shadow_map_pcf would return it, fetching
// the map only where no tree node decides.
fn tree_visibility(
    slice: u32,
    texel: vec2<f32>,
    depth: f32,
    cache: ptr<function, NodeCache>,
    counters: ptr<function, TreeCounters>,
) -> f32 {
    let line = shadow_lines[slice];
    let s = dot(texel - line.origin, line.step) / dot(line.step, line.step);
    let leaf_f = floor(s);
    if line.valid != 0u && leaf_f >= 0.0 && leaf_f < f32(far.tree_leaves) {
        let leaf = u32(leaf_f);
        (*counters).decisions += 1u;
        if (*cache).valid && (leaf >> (*cache).level) == (*cache).index {
            let v = node_verdict(depth, (*cache).min_depth, (*cache).max_depth);
            if v >= 0.0 {
                (*counters).level_sum += f32((*cache).level + 1u);
                return v;
            }
        }
        let base = slice * 2u * far.tree_leaves;
        for (var l = i32(far.tree_levels); l >= 0; l -= 1) {
            let index = leaf >> u32(l);
            let node = minmax_tree[base + level_offset(far.tree_leaves, u32(l)) + index];
            (*counters).nodes_visited += 1u;
            let v = node_verdict(depth, node.x, node.y);
            if v >= 0.0 {
                *cache = NodeCache(u32(l), index, node.x, node.y, true);
                (*counters).level_sum += f32(l + 1);
                return v;
            }
        }
    }
    (*counters).shadow_map_fetches += 4u;
    return shadow_map_pcf(shadow_map, frame.shadow_map_size, texel, depth);
}

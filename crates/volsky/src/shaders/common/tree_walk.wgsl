// Visible factor culling: traversal of a slice's 1D min-max tree over a
// march step (tree_lit_fraction). Twin: far::minmax::tree_lit_fraction.
//
// The caller passes the slice's tree (SliceTree: its shadow-map line, row
// and the trees' shape) and the trees' texture (far/minmax_tree.wgsl's
// layout); shadow_map comes from common::bindings.

#import common::types
#import common::bindings
#import common::shadow
#import common::minmax

// true in the chen2011 baseline's pipelines (far::FarVisibility::
// Rectified): the trees' leaves hold the rectified shadow map's depth (one
// bilinear sample each, far/minmax_tree.wgsl), and a leaf that the
// section's depths straddle is lit where the section passes above that
// depth, with no fetch of the map: Chen et al. 2011's verdicts against
// their rectified map.
override FAR_RECTIFIED: bool = false;

// The fraction of the stretch from depth z0 to z1 (linear along it) that
// lies at or above depth d, i.e. lit against a rectified leaf of depth d.
fn rectified_lit_fraction(z0: f32, z1: f32, d: f32) -> f32 {
    if max(z0, z1) <= d {
        return 1.0;
    }
    if min(z0, z1) > d {
        return 0.0;
    }
    // The crossing, as a fraction of the stretch from the z0 end.
    let x = clamp((d - z0) / (z1 - z0), 0.0, 1.0);
    return select(1.0 - x, x, z1 > z0);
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

// One slice's tree as the walk reads it: the slice's line across the shadow
// map (shadow_lines[row]), its row of the trees' texture, and the trees'
// leaves and levels (far.tree_leaves, far.tree_levels).
struct SliceTree {
    line: ShadowLine,
    row: u32,
    leaves: u32,
    levels: u32,
}

fn slice_tree(far: FarParams, line: ShadowLine, slice: u32) -> SliceTree {
    return SliceTree(line, slice, far.tree_leaves, far.tree_levels);
}

fn tree_counters() -> TreeCounters {
    return TreeCounters(0u, 0u, 0.0, 0u);
}

// Mean deciding level over the tree's levels + 1, in [0, 1]; -1 if none.
fn mean_decision_level(c: TreeCounters, tree_levels: u32) -> f32 {
    if c.decisions == 0u {
        return -1.0;
    }
    return c.level_sum / f32(c.decisions) / f32(tree_levels + 1u);
}


// A section shorter than SECTION_POINT_LEAVES (far::minmax, prelude) along
// the line (a very short step, or one that runs nearly along the sun's rays)
// is taken as this long around its middle's projection, at its middle's
// depth, and inside the tree if that projection is.

// A ray section on a slice's line, in leaves: s0 .. s0 + ds with the depth
// linear along it, and the part lo .. hi of it that the tree covers. Not
// `valid` where the line is not: the line misses the map, and so do all of
// the slice's rays (they project onto it), so the section is lit.
// Twin: far::minmax::LineSection.
struct LineSection {
    s0: f32,
    ds: f32,
    z0: f32,
    slope: f32,
    lo: f32,
    hi: f32,
    valid: bool,
}

fn line_section(line: ShadowLine, tree_leaves: u32, a: vec3<f32>, b: vec3<f32>) -> LineSection {
    let inv = 1.0 / dot(line.step, line.step);
    let s_a = dot(a.xy - line.origin, line.step) * inv;
    let s_b = dot(b.xy - line.origin, line.step) * inv;
    var sec: LineSection;
    sec.valid = line.valid != 0u;
    let backwards = s_b < s_a;
    sec.ds = abs(s_b - s_a);
    sec.s0 = min(s_a, s_b);
    sec.z0 = select(a.z, b.z, backwards);
    sec.slope = (select(b.z, a.z, backwards) - sec.z0) / max(sec.ds, SECTION_POINT_LEAVES);
    let n = f32(tree_leaves);
    if sec.ds < SECTION_POINT_LEAVES {
        // Kept on the tree when the point is: a point at the line's very
        // start (the camera's projection) must not be half off it.
        let s_m = 0.5 * (s_a + s_b);
        sec.s0 = select(s_m - 0.5 * SECTION_POINT_LEAVES, clamp(s_m - 0.5 * SECTION_POINT_LEAVES, 0.0,
            n - SECTION_POINT_LEAVES), s_m >= 0.0 && s_m <= n);
        sec.ds = SECTION_POINT_LEAVES;
        sec.z0 = 0.5 * (a.z + b.z);
        sec.slope = 0.0;
    }
    sec.lo = clamp(sec.s0, 0.0, n);
    sec.hi = clamp(sec.s0 + sec.ds, 0.0, n);
    return sec;
}

fn section_depth(sec: LineSection, s: f32) -> f32 {
    return sec.z0 + sec.slope * (s - sec.s0);
}

// Fraction of the ray section from shadow-map coordinates a to b (texels xy,
// biased depth z) that the sun lights, from the tree: walking the section
// along the line, a node whose [min, max] decides the depths over its stretch
// of the section settles that stretch, and an undecided leaf takes the PCF at
// the middle of its stretch. Stretches off the tree are off the map, so lit.
// The cache carries the last deciding node from one section of a ray to the
// next. Equals per_leaf_lit_fraction (far/tree_check.wgsl).
// Twin: far::minmax::tree_lit_fraction.
fn tree_lit_fraction(
    tree: SliceTree,
    minmax_tree: texture_2d<f32>,
    a: vec3<f32>,
    b: vec3<f32>,
    cache: ptr<function, NodeCache>,
    counters: ptr<function, TreeCounters>,
) -> f32 {
    let line = tree.line;
    let slice = tree.row;
    let sec = line_section(line, tree.leaves, a, b);
    if !sec.valid {
        return 1.0;
    }
    let leaves = tree.leaves;
    let lo = sec.lo;
    let hi = sec.hi;
    var lit = sec.ds - (hi - lo);
    var c = lo;
    // The last deciding node settles a stretch that lies inside it without
    // a fetch, wherever its min-max decides the stretch's depths: any node
    // the walk would reach is that node or a descendant, which decides
    // alike. Selects, not branches: on lavapipe the walk below then runs no
    // iteration when every lane is settled.
    if (*cache).valid {
        let node_lo = f32((*cache).index << (*cache).level);
        let node_hi = f32(((*cache).index + 1u) << (*cache).level);
        let zc = section_depth(sec, lo);
        let ze = section_depth(sec, hi);
        let inside = c < hi && lo >= node_lo && hi <= node_hi;
        let all_lit = inside && max(zc, ze) <= (*cache).min_depth;
        let all_shadowed = inside && min(zc, ze) > (*cache).max_depth;
        lit += select(0.0, hi - lo, all_lit);
        let settled = all_lit || all_shadowed;
        c = select(c, hi, settled);
        (*counters).decisions += select(0u, 1u, settled);
        (*counters).level_sum += select(0.0, f32((*cache).level + 1u), settled);
    }
    var leaf = min(u32(lo), leaves - 1u);
    // Start no higher than the smallest node that holds the whole stretch
    // (an ancestor decides only where it would), nor than the parent of the
    // last deciding node while the stretch starts inside that node.
    let last = min(u32(max(ceil(hi), 1.0)) - 1u, leaves - 1u);
    var level = min(tree.levels, 32u - countLeadingZeros(leaf ^ max(last, leaf)));
    if (*cache).valid && (leaf >> (*cache).level) == (*cache).index {
        level = min((*cache).level + 1u, level);
    }
    for (var iterations = 0u; c < hi && iterations < 8u * leaves; iterations += 1u) {
        let index = leaf >> level;
        let node = textureLoad(minmax_tree, vec2<u32>(level_offset(leaves, level) + index, slice), 0).xy;
        (*counters).nodes_visited += 1u;
        let e = min(f32((index + 1u) << level), hi);
        let zc = section_depth(sec, c);
        let ze = section_depth(sec, e);
        var v: f32;
        var deciding_level = f32(level + 1u);
        if max(zc, ze) <= node.x {
            v = 1.0;
        } else if min(zc, ze) > node.y {
            v = 0.0;
        } else if level == 0u && FAR_RECTIFIED {
            v = rectified_lit_fraction(zc, ze, node.x);
        } else if level == 0u {
            let m = 0.5 * (c + e);
            (*counters).shadow_map_fetches += 4u;
            v = shadow_map_pcf(shadow_map, frame.shadow_map_size, line.origin + line.step * m, section_depth(sec, m));
            deciding_level = 0.0;
        } else {
            level -= 1u;
            continue;
        }
        *cache = NodeCache(level, index, node.x, node.y, true);
        (*counters).decisions += 1u;
        (*counters).level_sum += deciding_level;
        lit += v * (e - c);
        c = e;
        leaf = (index + 1u) << level;
        level = min(tree.levels, countTrailingZeros(leaf));
    }
    // The stretches' lengths may sum to an ulp past the section's.
    return clamp(lit / sec.ds, 0.0, 1.0);
}

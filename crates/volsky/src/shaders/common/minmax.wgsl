// The slices' 1D min-max trees: their lines in the shadow map and the
// trees' layout, shared by the pass that builds them (far/minmax_tree.wgsl)
// and the traversal (common::tree_walk). Twin: far::minmax.
//
// LEAF_MARGIN_TEXELS and LINE_BACK_TEXELS come from far::minmax (prelude).

// A slice's line in shadow-map texels: leaf k covers origin + [k, k + 1] * step.
struct ShadowLine {
    origin: vec2<f32>,
    step: vec2<f32>,
    valid: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// Where level `level` starts in a tree's row (leaves first).
fn level_offset(leaves: u32, level: u32) -> u32 {
    return 2u * leaves - ((2u * leaves) >> level);
}

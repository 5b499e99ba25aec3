//! Visible factor culling (VFC): per epipolar slice, a 1D min-max binary tree
//! over the shadow-map depths along the line that all of the slice's camera
//! rays project onto. No rectification: the line is simply sampled in
//! shadow-map space from the camera's projection O_uv along D_uv.
//! Twin of shaders/common/minmax.wgsl, shaders/common/tree_walk.wgsl and
//! far/minmax_tree.wgsl.
//!
//! Exactness: a leaf holds the min and max of every texel that any 2x2 PCF
//! lookup on its stretch of the line can touch (with a small margin for
//! rounding), and a node those of its leaves. A sample whose biased depth is
//! at most a node's min is lit by every tap, and one beyond its max is
//! shadowed by every tap; otherwise the finest level falls back to the PCF
//! itself. So the tree's visibility equals the per-step shadow-map test,
//! sample for sample.
//!
//! The march asks for more than points: `tree_lit_fraction` walks a whole
//! step's stretch of the line, settling it node by node and fetching the PCF
//! only at undecided leaves, so a step's lit fraction is resolved at the
//! tree's leaf resolution however long the step is. It equals the PCF taken
//! at every leaf the step crosses (`per_leaf_lit_fraction`).

pub use crate::constants::{LEAF_MARGIN_TEXELS, LINE_BACK_TEXELS, SECTION_POINT_LEAVES};
use crate::reference::shadow::{shadow_map_bilinear_depth, shadow_map_pcf, ShadowMapData};
use glam::{DVec2, DVec3};

/// The line of one slice in shadow-map texel coordinates: leaf k covers
/// origin + [k, k + 1] * step.
#[derive(Debug, Clone, Copy)]
pub struct ShadowLine {
    pub origin: DVec2,
    pub step: DVec2,
    pub valid: bool,
}

/// Clips the line from the camera's projection `camera` through `far` (both
/// texel coordinates) to the map, from LINE_BACK_TEXELS before the camera,
/// and divides it into `leaves` steps.
pub fn slice_shadow_line(camera: DVec2, far: DVec2, size: u32, leaves: u32) -> ShadowLine {
    let mut dir = far - camera;
    if dir.length() < 1e-6 {
        dir = DVec2::X;
    }
    let dir = dir.normalize();
    let n = size as f64;
    let (t_near, t_far) = crate::far::epipolar::screen_ray_interval(DVec2::splat(n), camera, dir);
    let t0 = t_near.max(-LINE_BACK_TEXELS);
    if t_far <= t0 {
        return ShadowLine { origin: camera, step: dir, valid: false };
    }
    ShadowLine { origin: camera + dir * t0, step: dir * ((t_far - t0) / leaves as f64), valid: true }
}

/// Level offsets in the flattened tree: level l starts at 2n - 2n / 2^l.
pub fn level_offset(leaves: u32, level: u32) -> u32 {
    2 * leaves - ((2 * leaves) >> level)
}

/// All levels of one slice's tree, [min, max] per node, leaves first.
pub fn build_tree(map: &ShadowMapData<'_>, line: &ShadowLine, leaves: u32) -> Vec<[f32; 2]> {
    let mut tree = vec![[1.0f32, 1.0f32]; (2 * leaves - 1) as usize];
    let hi = map.size as i64 - 1;
    for k in 0..leaves {
        let a = line.origin + line.step * k as f64;
        let b = a + line.step;
        let lo = (a.min(b) - 0.5 - LEAF_MARGIN_TEXELS).floor();
        let up = (a.max(b) - 0.5 + LEAF_MARGIN_TEXELS).floor() + 1.0;
        let (x0, x1) = ((lo.x as i64).clamp(0, hi), (up.x as i64).clamp(0, hi));
        let (y0, y1) = ((lo.y as i64).clamp(0, hi), (up.y as i64).clamp(0, hi));
        let mut node = [f32::INFINITY, f32::NEG_INFINITY];
        for y in y0..=y1 {
            for x in x0..=x1 {
                let d = map.depth[(y * map.size as i64 + x) as usize];
                node = [node[0].min(d), node[1].max(d)];
            }
        }
        tree[k as usize] = node;
    }
    build_upper_levels(&mut tree, leaves);
    tree
}

/// Each level above the leaves: the min and max of its two children.
fn build_upper_levels(tree: &mut [[f32; 2]], leaves: u32) {
    for l in 1..=leaves.trailing_zeros() {
        let (src, dst) = (level_offset(leaves, l - 1), level_offset(leaves, l));
        for j in 0..(leaves >> l) {
            let a = tree[(src + 2 * j) as usize];
            let b = tree[(src + 2 * j + 1) as usize];
            tree[(dst + j) as usize] = [a[0].min(b[0]), a[1].max(b[1])];
        }
    }
}

/// chen2011's trees (FarVisibility::Rectified): the slice's line resampled
/// once per leaf (the shadow map's bilinear depth at the leaf's middle, Chen
/// et al. 2011's rectified map), each leaf's min and max that one depth.
/// Twin: minmax_tree.wgsl with FAR_RECTIFIED.
pub fn build_rectified_tree(map: &ShadowMapData<'_>, line: &ShadowLine, leaves: u32) -> Vec<[f32; 2]> {
    let mut tree = vec![[1.0f32, 1.0f32]; (2 * leaves - 1) as usize];
    for k in 0..leaves {
        let d = shadow_map_bilinear_depth(map, line.origin + line.step * (k as f64 + 0.5)) as f32;
        tree[k as usize] = [d, d];
    }
    build_upper_levels(&mut tree, leaves);
    tree
}

/// chen2011's verdict on a stretch of a rectified leaf whose section depth
/// runs from z0 to z1 against the leaf's one depth d: lit where the section
/// lies in front of d, so the lit part of a stretch that crosses d is the
/// fraction on the near side of the crossing, with no fetch. Twin: WGSL
/// common::tree_walk::rectified_lit_fraction.
pub fn rectified_lit_fraction(z0: f64, z1: f64, d: f64) -> f64 {
    if z0.max(z1) <= d {
        return 1.0;
    }
    if z0.min(z1) > d {
        return 0.0;
    }
    let x = ((d - z0) / (z1 - z0)).clamp(0.0, 1.0);
    if z1 > z0 {
        x
    } else {
        1.0 - x
    }
}

/// Counters of one traversal.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct TreeStats {
    pub nodes_visited: u64,
    pub shadow_map_fetches: u64,
}

/// The last decisive node, reused while samples stay inside it.
#[derive(Debug, Clone, Copy, Default)]
pub struct NodeCache {
    pub level: u32,
    pub index: u32,
    pub min: f32,
    pub max: f32,
    pub valid: bool,
}

/// One slice's tree and what its traversal reads: the shadow map, the
/// slice's line and the nodes of `build_tree` (2 leaves - 1 of them).
#[derive(Clone, Copy)]
pub struct SliceTree<'a> {
    pub map: &'a ShadowMapData<'a>,
    pub line: &'a ShadowLine,
    pub nodes: &'a [[f32; 2]],
    /// chen2011's rectified tree (build_rectified_tree): an undecided leaf
    /// takes rectified_lit_fraction against its depth, not the PCF.
    pub rectified: bool,
}

impl SliceTree<'_> {
    pub fn leaves(&self) -> u32 {
        self.nodes.len().div_ceil(2) as u32
    }
}

/// Visibility of the sun at texel coordinates `texel` with biased depth
/// `depth` (both as the per-step test computes them), from the tree: 1 or 0
/// where a node decides, else the PCF at the finest level. Returns the value
/// and the level that decided (levels + 1 for the PCF, 0 outside the map).
/// No shader runs this point query (the march walks whole steps with
/// `tree_lit_fraction`); it is the per-sample statement of the tree's
/// exactness that the property test checks against the PCF.
pub fn tree_visibility(
    t: &SliceTree<'_>,
    texel: DVec2,
    depth: f64,
    cache: &mut NodeCache,
    stats: &mut TreeStats,
) -> (f64, u32) {
    let (map, tree, line, leaves) = (t.map, t.nodes, t.line, t.leaves());
    let n = map.size as f64;
    if texel.x < 0.0 || texel.y < 0.0 || texel.x > n || texel.y > n {
        return (1.0, 0);
    }
    let levels = leaves.trailing_zeros();
    let s = (texel - line.origin).dot(line.step) / line.step.length_squared();
    let leaf = s.floor();
    if line.valid && leaf >= 0.0 && leaf < leaves as f64 {
        let leaf = leaf as u32;
        let decide = |min: f32, max: f32| -> Option<f64> {
            if depth <= min as f64 {
                Some(1.0)
            } else if depth > max as f64 {
                Some(0.0)
            } else {
                None
            }
        };
        if cache.valid && (leaf >> cache.level) == cache.index {
            if let Some(v) = decide(cache.min, cache.max) {
                return (v, cache.level + 1);
            }
        }
        for l in (0..=levels).rev() {
            let index = leaf >> l;
            let [min, max] = tree[(level_offset(leaves, l) + index) as usize];
            stats.nodes_visited += 1;
            if let Some(v) = decide(min, max) {
                *cache = NodeCache { level: l, index, min, max, valid: true };
                return (v, l + 1);
            }
        }
    }
    stats.shadow_map_fetches += 4;
    (shadow_map_pcf(map, texel, depth), levels + 2)
}

/// Fraction of the ray section from shadow-map coordinates `a` to `b`
/// (texels xy, biased depth z) that the sun lights, from the tree: walking
/// the section along the line, a node whose [min, max] decides the depths
/// over its stretch of the section settles that stretch, and an undecided
/// leaf takes the PCF at the middle of its stretch. Stretches off the tree
/// are off the map, so lit. The cache carries the last deciding node from
/// one section of a ray to the next.
pub fn tree_lit_fraction(t: &SliceTree<'_>, a: DVec3, b: DVec3, cache: &mut NodeCache, stats: &mut TreeStats) -> f64 {
    let (map, tree, line, leaves) = (t.map, t.nodes, t.line, t.leaves());
    let Some(sec) = LineSection::new(line, leaves, a, b) else {
        return 1.0;
    };
    let levels = leaves.trailing_zeros();
    let (lo, hi) = (sec.lo, sec.hi);
    let mut lit = sec.off_tree();
    let mut c = lo;
    // The last deciding node settles a stretch that lies inside it without
    // a fetch, wherever its min-max decides the stretch's depths: any node
    // the walk would reach is that node or a descendant, which decides
    // alike.
    if cache.valid && c < hi {
        let (node_lo, node_hi) = ((cache.index << cache.level) as f64, ((cache.index + 1) << cache.level) as f64);
        if lo >= node_lo && hi <= node_hi {
            let (zc, ze) = (sec.depth_at(c), sec.depth_at(hi));
            if zc.max(ze) <= cache.min as f64 {
                lit += hi - c;
                c = hi;
            } else if zc.min(ze) > cache.max as f64 {
                c = hi;
            }
        }
    }
    let mut leaf = (lo as u32).min(leaves - 1);
    // Start no higher than the smallest node that holds the whole stretch
    // (an ancestor decides only where it would), nor than the parent of the
    // last deciding node while the stretch starts inside that node.
    let last = ((hi.ceil().max(1.0) as u32) - 1).min(leaves - 1);
    let mut level = levels.min(32 - (leaf ^ last.max(leaf)).leading_zeros());
    if cache.valid && (leaf >> cache.level) == cache.index {
        level = (cache.level + 1).min(level);
    }
    let mut iterations = 0;
    while c < hi && iterations < 8 * leaves {
        iterations += 1;
        let index = leaf >> level;
        let [min, max] = tree[(level_offset(leaves, level) + index) as usize];
        stats.nodes_visited += 1;
        let e = (((index + 1) << level) as f64).min(hi);
        let (zc, ze) = (sec.depth_at(c), sec.depth_at(e));
        let v = if zc.max(ze) <= min as f64 {
            1.0
        } else if zc.min(ze) > max as f64 {
            0.0
        } else if level == 0 && t.rectified {
            rectified_lit_fraction(zc, ze, min as f64)
        } else if level == 0 {
            let m = 0.5 * (c + e);
            stats.shadow_map_fetches += 4;
            shadow_map_pcf(map, line.origin + line.step * m, sec.depth_at(m))
        } else {
            level -= 1;
            continue;
        };
        *cache = NodeCache { level, index, min, max, valid: true };
        lit += v * (e - c);
        c = e;
        leaf = (index + 1) << level;
        level = leaf.trailing_zeros().min(levels);
    }
    // The stretches' lengths may sum to an ulp past the section's.
    (lit / sec.ds).clamp(0.0, 1.0)
}

/// The lit fraction of the section from `a` to `b`, leaf by leaf: `stretch`
/// gives the lit part of the stretch from c to e (line coordinates) inside
/// one leaf, and the stretches are weighted by their lengths.
fn per_leaf(
    line: &ShadowLine,
    leaves: u32,
    a: DVec3,
    b: DVec3,
    stretch: impl Fn(&LineSection, f64, f64) -> f64,
) -> f64 {
    let Some(sec) = LineSection::new(line, leaves, a, b) else {
        return 1.0;
    };
    let mut lit = sec.off_tree();
    let mut c = sec.lo;
    while c < sec.hi {
        let e = (c.floor() + 1.0).min(sec.hi);
        lit += stretch(&sec, c, e) * (e - c);
        c = e;
    }
    (lit / sec.ds).clamp(0.0, 1.0)
}

/// chen2011's fraction by brute force: on every leaf the section crosses,
/// rectified_lit_fraction of its stretch against the leaf's rectified depth
/// (the bilinear depth at the leaf's middle). This is what
/// `tree_lit_fraction` over a rectified tree must equal.
pub fn per_leaf_rectified_lit_fraction(
    map: &ShadowMapData<'_>,
    line: &ShadowLine,
    leaves: u32,
    a: DVec3,
    b: DVec3,
) -> f64 {
    per_leaf(line, leaves, a, b, |sec, c, e| {
        let d = shadow_map_bilinear_depth(map, line.origin + line.step * (c.floor() + 0.5)) as f32;
        rectified_lit_fraction(sec.depth_at(c), sec.depth_at(e), d as f64)
    })
}

/// The same fraction by brute force: the PCF at the middle of the section's
/// stretch over every leaf it crosses. This is what `tree_lit_fraction`
/// must equal.
pub fn per_leaf_lit_fraction(map: &ShadowMapData<'_>, line: &ShadowLine, leaves: u32, a: DVec3, b: DVec3) -> f64 {
    per_leaf(line, leaves, a, b, |sec, c, e| {
        let m = 0.5 * (c + e);
        shadow_map_pcf(map, line.origin + line.step * m, sec.depth_at(m))
    })
}

/// A ray section on a slice's line, in leaves: s0 .. s0 + ds with the depth
/// linear along it, and the part lo .. hi of it that the tree covers.
struct LineSection {
    s0: f64,
    ds: f64,
    z0: f64,
    slope: f64,
    lo: f64,
    hi: f64,
}

impl LineSection {
    /// None where the line is not valid: it misses the map, and so do all of
    /// the slice's rays (they project onto it), so the section is lit. A
    /// section shorter than SECTION_POINT_LEAVES (a very short step, or one
    /// that runs nearly along the sun's rays) is taken as that long around
    /// its middle's projection, at its middle's depth, and inside the tree if
    /// that projection is.
    fn new(line: &ShadowLine, leaves: u32, a: DVec3, b: DVec3) -> Option<Self> {
        if !line.valid {
            return None;
        }
        let inv = 1.0 / line.step.length_squared();
        let s_a = (a.truncate() - line.origin).dot(line.step) * inv;
        let s_b = (b.truncate() - line.origin).dot(line.step) * inv;
        let ds = (s_b - s_a).abs();
        let n = leaves as f64;
        let (s0, ds, z0, slope) = if ds < SECTION_POINT_LEAVES {
            // Kept on the tree when the point is: a point at the line's very
            // start (the camera's projection) must not be half off it.
            let s_m = 0.5 * (s_a + s_b);
            let s0 = s_m - 0.5 * SECTION_POINT_LEAVES;
            let s0 = if (0.0..=n).contains(&s_m) { s0.clamp(0.0, n - SECTION_POINT_LEAVES) } else { s0 };
            (s0, SECTION_POINT_LEAVES, 0.5 * (a.z + b.z), 0.0)
        } else {
            let (s0, z0, z1) = if s_b < s_a { (s_b, b.z, a.z) } else { (s_a, a.z, b.z) };
            (s0, ds, z0, (z1 - z0) / ds)
        };
        Some(LineSection { s0, ds, z0, slope, lo: s0.clamp(0.0, n), hi: (s0 + ds).clamp(0.0, n) })
    }

    fn depth_at(&self, s: f64) -> f64 {
        self.z0 + self.slope * (s - self.s0)
    }

    /// The length off the tree: off the map, so lit.
    fn off_tree(&self) -> f64 {
        self.ds - (self.hi - self.lo)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A random shadow map with structure: a few raised blocks over a floor.
    fn shadow_map(size: u32, seed: u64) -> Vec<f32> {
        let mut state = seed | 1;
        let mut rand = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut depth = vec![0.8f32; (size * size) as usize];
        for _ in 0..6 {
            let (cx, cy, r) = (rand() * size as f64, rand() * size as f64, 1.0 + rand() * size as f64 / 4.0);
            let top = (0.2 + 0.5 * rand()) as f32;
            for y in 0..size {
                for x in 0..size {
                    if (x as f64 - cx).abs() < r && (y as f64 - cy).abs() < r {
                        let i = (y * size + x) as usize;
                        depth[i] = depth[i].min(top + 0.05 * rand() as f32);
                    }
                }
            }
        }
        depth
    }

    /// A random shadow map of 2^size_log2 texels a side, a slice line from
    /// `camera` (in map sizes) at `angle`, and its tree.
    struct Case {
        depth: Vec<f32>,
        size: u32,
        cam: DVec2,
        dir: DVec2,
        line: ShadowLine,
        tree: Vec<[f32; 2]>,
    }

    fn case(seed: u64, size_log2: u32, camera: (f64, f64), angle: f64) -> Case {
        let size = 1u32 << size_log2;
        let depth = shadow_map(size, seed);
        let n = size as f64;
        let cam = DVec2::new(camera.0, camera.1) * n;
        let dir = DVec2::new(angle.cos(), angle.sin());
        let line = slice_shadow_line(cam, cam + dir * n, size, size);
        let tree = build_tree(&ShadowMapData { depth: &depth, size }, &line, size);
        Case { depth, size, cam, dir, line, tree }
    }

    /// A ray over a random map: the map's seed and size, the camera (in map
    /// sizes) and the line's angle, and the depth along the ray z0 + dz t for
    /// t in 0 .. 1 over `reach` map sizes.
    #[derive(Debug, Clone, Copy)]
    struct RandomRay {
        seed: u64,
        size_log2: u32,
        camera: (f64, f64),
        angle: f64,
        z0: f64,
        dz: f64,
        reach: f64,
    }

    prop_compose! {
        fn random_ray()(
            seed in any::<u64>(),
            size_log2 in 3u32..7,
            camera in (-0.5f64..1.5, -0.5f64..1.5),
            angle in 0.0f64..std::f64::consts::TAU,
            z0 in 0.0f64..1.0,
            dz in -1.0f64..1.0,
            reach in 0.1f64..2.0,
        ) -> RandomRay {
            RandomRay { seed, size_log2, camera, angle, z0, dz, reach }
        }
    }

    /// chen2011's rule on a stretch against one depth: in front lit,
    /// behind shadowed, and a crossing lit on its near side only.
    #[test]
    fn the_rectified_rule_splits_a_stretch_at_its_crossing() {
        assert_eq!(rectified_lit_fraction(0.2, 0.4, 0.5), 1.0);
        assert_eq!(rectified_lit_fraction(0.6, 0.7, 0.5), 0.0);
        assert_eq!(rectified_lit_fraction(0.5, 0.5, 0.5), 1.0);
        // Deeper along the stretch: lit up to the crossing, a quarter in.
        assert!((rectified_lit_fraction(0.4, 0.8, 0.5) - 0.25).abs() < 1e-12);
        // Shallower along it: lit from the crossing on.
        assert!((rectified_lit_fraction(0.8, 0.4, 0.5) - 0.25).abs() < 1e-12);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// For random rays over random shadow maps, the tree's visibility
        /// equals the per-step PCF test at every sample (32 per ray, with
        /// growing steps as the far level marches them).
        #[test]
        fn tree_verdict_equals_per_step_test(
            ray in random_ray(),
            wobble in -0.004f64..0.004,
        ) {
            let RandomRay { seed, size_log2, camera, angle, z0, dz, reach } = ray;
            let Case { depth, size, cam, dir, line, tree } = case(seed, size_log2, camera, angle);
            let map = ShadowMapData { depth: &depth, size };
            let n = size as f64;
            let slice_tree = SliceTree { map: &map, line: &line, nodes: &tree, rectified: false };
            let mut cache = NodeCache::default();
            let mut stats = TreeStats::default();
            let steps = 32;
            for i in 0..steps {
                // Midpoints of growing steps: t_i = i (i + 1) / (T (T + 1)).
                let t = (i as f64 + 0.5) * (i as f64 + 1.5) / (steps as f64 * (steps as f64 + 1.0));
                let perpendicular = DVec2::new(-dir.y, dir.x) * wobble;
                let texel = cam + dir * (t * reach * n * 1.5) + perpendicular;
                let z = (z0 + dz * t).clamp(0.0, 1.0) - 0.002;
                let (v, _) = tree_visibility(&slice_tree, texel, z, &mut cache, &mut stats);
                let inside = texel.x >= 0.0 && texel.y >= 0.0 && texel.x <= n && texel.y <= n;
                let expected = if inside { shadow_map_pcf(&map, texel, z) } else { 1.0 };
                prop_assert_eq!(v, expected, "sample {} at {} depth {}", i, texel, z);
            }
        }

        /// For random rays over random shadow maps, walking the tree gives
        /// every section's lit fraction exactly as the per-leaf PCF does
        /// (24 consecutive growing sections per ray, the cache carried along
        /// as the march carries it), and never more fetches.
        #[test]
        fn tree_lit_fraction_equals_per_leaf_test(
            ray in random_ray(),
            backwards in any::<bool>(),
        ) {
            let RandomRay { seed, size_log2, camera, angle, z0, dz, reach } = ray;
            let Case { depth, size, cam, dir, line, tree } = case(seed, size_log2, camera, angle);
            let map = ShadowMapData { depth: &depth, size };
            let (n, leaves) = (size as f64, size);
            let slice_tree = SliceTree { map: &map, line: &line, nodes: &tree, rectified: false };
            let mut cache = NodeCache::default();
            let mut stats = TreeStats::default();
            let steps = 24;
            let point = |i: u32| {
                let t = i as f64 * (i as f64 + 1.0) / (steps as f64 * (steps as f64 + 1.0));
                let t = if backwards { 1.0 - t } else { t };
                let texel = cam + dir * (t * reach * n * 1.5);
                texel.extend((z0 + dz * t).clamp(0.0, 1.0) - 0.002)
            };
            let mut leaf_fetches = 0u64;
            for i in 0..steps {
                let (a, b) = (point(i), point(i + 1));
                let f = tree_lit_fraction(&slice_tree, a, b, &mut cache, &mut stats);
                let expected = per_leaf_lit_fraction(&map, &line, leaves, a, b);
                prop_assert!((f - expected).abs() <= 1e-9, "section {} from {} to {}: {} vs {}", i, a, b, f, expected);
                prop_assert!((0.0..=1.0).contains(&f), "section {}: {:e}", i, f);
                let crossed = ((a.truncate() - line.origin).dot(line.step) / line.step.length_squared()).floor()
                    - ((b.truncate() - line.origin).dot(line.step) / line.step.length_squared()).floor();
                leaf_fetches += 4 * (crossed.abs() as u64 + 1);
            }
            prop_assert!(stats.shadow_map_fetches <= leaf_fetches, "{:?} > {}", stats, leaf_fetches);
        }

        /// chen2011's rule: over the rectified tree of random shadow maps,
        /// walking the tree gives every section's lit fraction exactly as
        /// the rule applied leaf by leaf does (rectified_lit_fraction
        /// against each leaf's rectified depth), with no shadow-map fetch.
        #[test]
        fn rectified_tree_lit_fraction_equals_the_per_leaf_rule(
            ray in random_ray(),
            backwards in any::<bool>(),
        ) {
            let RandomRay { seed, size_log2, camera, angle, z0, dz, reach } = ray;
            let Case { depth, size, cam, dir, line, .. } = case(seed, size_log2, camera, angle);
            let map = ShadowMapData { depth: &depth, size };
            let (n, leaves) = (size as f64, size);
            let tree = build_rectified_tree(&map, &line, leaves);
            let slice_tree = SliceTree { map: &map, line: &line, nodes: &tree, rectified: true };
            let mut cache = NodeCache::default();
            let mut stats = TreeStats::default();
            let steps = 24;
            let point = |i: u32| {
                let t = i as f64 / steps as f64;
                let t = if backwards { 1.0 - t } else { t };
                let texel = cam + dir * (t * reach * n * 1.5);
                texel.extend((z0 + dz * t).clamp(0.0, 1.0) - 0.002)
            };
            for i in 0..steps {
                let (a, b) = (point(i), point(i + 1));
                let f = tree_lit_fraction(&slice_tree, a, b, &mut cache, &mut stats);
                let expected = per_leaf_rectified_lit_fraction(&map, &line, leaves, a, b);
                prop_assert!((f - expected).abs() <= 1e-9, "section {} from {} to {}: {} vs {}", i, a, b, f, expected);
            }
            prop_assert_eq!(stats.shadow_map_fetches, 0);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(100))]

        /// A section that runs along the sun's rays (it projects to a point
        /// of the line) is lit as the PCF at that point says, through the
        /// same walk; one off the line's stretch of map is lit.
        #[test]
        fn point_sections_take_the_pcf_at_their_projection(
            ray in random_ray(),
            s in 0.0f64..1.0,
            dz in -1e-4f64..1e-4,
        ) {
            let RandomRay { seed, size_log2, camera, angle, z0, .. } = ray;
            let Case { depth, size, cam, dir, line, tree } = case(seed, size_log2, camera, angle);
            prop_assume!(line.valid);
            let map = ShadowMapData { depth: &depth, size };
            let slice_tree = SliceTree { map: &map, line: &line, nodes: &tree, rectified: false };
            // Leaf centres and quarters, away from the leaf boundaries that an
            // SECTION_POINT_LEAVES-long section could straddle.
            let s = ((s * size as f64).floor() + 0.25 + 0.5 * (s * 7.0).fract()).min(size as f64 - 0.5);
            let texel = line.origin + line.step * s;
            let (a, b) = (texel.extend(z0), texel.extend(z0 + dz));
            let mut stats = TreeStats::default();
            let f = tree_lit_fraction(&slice_tree, a, b, &mut NodeCache::default(), &mut stats);
            let expected = shadow_map_pcf(&map, texel, z0 + 0.5 * dz);
            prop_assert!((f - expected).abs() <= 1e-9, "at leaf {}: {} vs {}", s, f, expected);
            prop_assert!((per_leaf_lit_fraction(&map, &line, size, a, b) - expected).abs() <= 1e-9);
            // At the line's very start, as the first step from a camera inside the map is.
            let start = line.origin.extend(z0);
            let f = tree_lit_fraction(&slice_tree, start, start, &mut NodeCache::default(), &mut stats);
            let expected = shadow_map_pcf(&map, line.origin + line.step * (0.5 * SECTION_POINT_LEAVES), z0);
            prop_assert!((f - expected).abs() <= 1e-9, "at the start: {} vs {}", f, expected);
            // Half a texel behind a camera well inside the map, where a ray
            // within a hair of the sun's direction may project: still on the tree.
            let n = size as f64;
            if cam.min_element() > 3.0 && cam.max_element() < n - 3.0 {
                let p = cam - dir * 0.5;
                let f = tree_lit_fraction(&slice_tree, p.extend(z0), p.extend(z0), &mut NodeCache::default(), &mut stats);
                let expected = shadow_map_pcf(&map, p, z0);
                prop_assert!((f - expected).abs() <= 1e-9, "behind the camera: {} vs {}", f, expected);
            }
            let behind = (line.origin - line.step * 3.0).extend(z0);
            let f = tree_lit_fraction(&slice_tree, behind, behind, &mut NodeCache::default(), &mut stats);
            prop_assert_eq!(f, 1.0);
        }
    }

    /// Depth 0.05 is in front of everything on the map: every query is lit,
    /// decided near the root without a fetch, and the cache keeps the node
    /// visits to a handful.
    #[test]
    fn the_tree_saves_fetches_on_a_simple_map() {
        let size = 256;
        let depth = shadow_map(size, 42);
        let map = ShadowMapData { depth: &depth, size };
        let cam = DVec2::new(10.0, 20.0);
        let dir = DVec2::new(1.0, 0.6).normalize();
        let line = slice_shadow_line(cam, cam + dir * 100.0, size, size);
        let tree = build_tree(&map, &line, size);
        let slice_tree = SliceTree { map: &map, line: &line, nodes: &tree, rectified: false };
        let (mut cache, mut stats) = (NodeCache::default(), TreeStats::default());
        for i in 0..256 {
            let texel = cam + dir * (i as f64);
            let (v, _) = tree_visibility(&slice_tree, texel, 0.05, &mut cache, &mut stats);
            assert_eq!(v, 1.0);
        }
        // The root decides once and the cache answers the rest.
        assert_eq!(stats.shadow_map_fetches, 0);
        assert!(stats.nodes_visited <= 4, "points: {stats:?}");
        let (mut cache, mut stats) = (NodeCache::default(), TreeStats::default());
        let mut lit = 0.0;
        for i in 0..16 {
            let a = (cam + dir * (10.0 * i as f64)).extend(0.05);
            let b = (cam + dir * (10.0 * (i + 1) as f64)).extend(0.05);
            lit += tree_lit_fraction(&slice_tree, a, b, &mut cache, &mut stats);
        }
        // Each section is settled by the root or, resuming from the cache,
        // by a node just below it that it walks across.
        assert_eq!(lit, 16.0);
        assert_eq!(stats.shadow_map_fetches, 0);
        assert!(stats.nodes_visited <= 32, "sections: {stats:?}");
    }
}

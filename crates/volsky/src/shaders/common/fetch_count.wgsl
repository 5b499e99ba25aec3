// The shadow-map texels that each invocation of a per-pixel march reads,
// summed per workgroup for the work counts that benchmarks report beside
// times. Imported by the light_visibility hooks of the per-pixel marches
// (common::brute_shadow, common::soft_shadow), which add to `fetches`.

// This invocation's shadow-map texel reads.
var<private> fetches: u32;
var<workgroup> group_fetches: atomic<u32>;

// The workgroup's fetches, after every invocation's march (every
// invocation calls it; the caller stores or adds the sum once).
fn workgroup_fetch_sum() -> u32 {
    // At most 64 pixels x 4096 steps x 16 texels per workgroup: a u32 holds it.
    atomicAdd(&group_fetches, fetches);
    workgroupBarrier();
    return atomicLoad(&group_fetches);
}

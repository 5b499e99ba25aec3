// The atmosphere's tables read by a pass, for the work counts that
// benchmarks report beside times: common::atmosphere's lut_bilinear_load
// counts this invocation's texels (table_texels), and an entry point of a
// volumetric pass ends with add_table_reads, which sums them over the
// workgroup and adds the sum to group 0's table_reads once. The per-frame
// sky-view table's build counts; the tables built once per atmosphere, the
// scene and the composite (the same for every method) do not. Rust:
// frame::WorkCounts::table_texels.

#import common::bindings
#import common::atmosphere

var<workgroup> group_table_texels: atomic<u32>;

// Every invocation of the workgroup calls it, in uniform control flow, after
// its work. A workgroup reads at most 64 rays x 4096 steps x 16 texels per
// step: a u32 holds its sum; the frame's total carries into the high word.
fn add_table_reads(local_index: u32) {
    atomicAdd(&group_table_texels, table_texels);
    workgroupBarrier();
    if local_index == 0u {
        let n = atomicLoad(&group_table_texels);
        if n > 0u {
            let old = atomicAdd(&table_reads[0], n);
            if old > 0xffffffffu - n {
                atomicAdd(&table_reads[1], 1u);
            }
        }
    }
}

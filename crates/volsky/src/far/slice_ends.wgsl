// Compute pass, one thread per slice: each epipolar slice's entry and exit
// points (slice_ends), stored once for the passes after it. Rust: far::Far.

#import common::types
#import common::epipolar

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var<storage, read_write> slice_records: array<SliceRecord>;

@compute @workgroup_size(SLICE_ENDS_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= far.slices {
        return;
    }
    slice_records[id.x] = slice_record(slice_ends(far, id.x));
}

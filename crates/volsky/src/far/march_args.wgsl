// Compute pass, one thread: the indirect dispatch size of the march from the
// number of samples that refinement marked. Rust: far::Far.

#import common::types

@group(1) @binding(0) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;
@group(1) @binding(1) var<storage, read_write> march_args: array<u32, 3>;

@compute @workgroup_size(1, 1, 1)
fn main() {
    let count = atomicLoad(&counters[COUNTER_RAY_MARCHED]);
    march_args[0] = (count + MARCH_WORKGROUP_SIZE - 1u) / MARCH_WORKGROUP_SIZE;
    march_args[1] = 1u;
    march_args[2] = 1u;
}

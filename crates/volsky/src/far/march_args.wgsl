// Compute pass, one thread, before each march: the indirect dispatch size of
// the march from the samples appended to the march list since the last
// batch (refinement's, then refinement on in-scattering's). The batch starts
// at COUNTER_MARCH_BASE; COUNTER_NEXT_MARCH_BASE remembers where the next
// one will. Rust: far::Far.


@group(1) @binding(0) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;
@group(1) @binding(1) var<storage, read_write> march_args: array<u32, 3>;

@compute @workgroup_size(1, 1, 1)
fn main() {
    let count = atomicLoad(&counters[COUNTER_RAY_MARCHED]);
    let base = atomicLoad(&counters[COUNTER_NEXT_MARCH_BASE]);
    atomicStore(&counters[COUNTER_MARCH_BASE], base);
    atomicStore(&counters[COUNTER_NEXT_MARCH_BASE], count);
    march_args[0] = (count - base + MARCH_WORKGROUP_SIZE - 1u) / MARCH_WORKGROUP_SIZE;
    march_args[1] = 1u;
    march_args[2] = 1u;
}

// Compute pass, one thread, after the unwarp: the indirect dispatch size of
// the fallback pass from the pixels the unwarp appended to the fallback list,
// split over y where x would pass the dispatch limit. Rust: far::Far.


@group(1) @binding(0) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;
@group(1) @binding(1) var<storage, read_write> fallback_args: array<u32, 3>;

@compute @workgroup_size(1, 1, 1)
fn main() {
    let groups = (atomicLoad(&counters[COUNTER_FALLBACK_PIXELS]) + MARCH_WORKGROUP_SIZE - 1u) / MARCH_WORKGROUP_SIZE;
    fallback_args[0] = min(groups, MAX_WORKGROUPS_PER_DIMENSION);
    fallback_args[1] = (groups + MAX_WORKGROUPS_PER_DIMENSION - 1u) / MAX_WORKGROUPS_PER_DIMENSION;
    fallback_args[2] = 1u;
}

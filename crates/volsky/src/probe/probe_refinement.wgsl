// Compute pass for tests: evaluates common::refinement's tests on given
// cases so that a test can compare them with their Rust twin
// (far::refinement). Rust: probe::Probe::refinement. Each case is
// PROBE_REFINEMENT_ROWS rows of four floats: (log length a, log length b,
// log threshold, k), (in-scattering a, n), (in-scattering b, step). Each
// output row is PROBE_REFINEMENT_OUTPUTS floats, 1 for true: depth break,
// in-scattering break, initial sample, a valid.

#import common::refinement

@group(1) @binding(0) var<storage, read> inputs: array<vec4<f32>>;
@group(1) @binding(1) var<storage, read_write> outputs: array<f32>;

@compute @workgroup_size(PROBE_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&inputs) / PROBE_REFINEMENT_ROWS {
        return;
    }
    let a = inputs[i * PROBE_REFINEMENT_ROWS];
    let b = inputs[i * PROBE_REFINEMENT_ROWS + 1u];
    let c = inputs[i * PROBE_REFINEMENT_ROWS + 2u];
    let o = i * PROBE_REFINEMENT_OUTPUTS;
    outputs[o] = select(0.0, 1.0, is_depth_break(a.x, a.y, a.z));
    outputs[o + 1u] = select(0.0, 1.0, is_inscatter_break(b.xyz, c.xyz, a.z));
    outputs[o + 2u] = select(0.0, 1.0, is_initial_sample(u32(a.w), u32(b.w), u32(c.w)));
    outputs[o + 3u] = select(0.0, 1.0, is_valid_log_length(a.x));
}

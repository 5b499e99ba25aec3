// Compute pass for tests: evaluates common::unwarp's blend_unwarp_samples on
// given cases so that a test can compare it with its Rust twin
// (far::unwarp). Rust: probe::Probe::unwarp. Each case is
// PROBE_UNWARP_ROWS rows of four floats: the four samples (inscatter,
// level; transmittance, surface; log length, slice weight, sample weight,
// side), then the pixel (log length, surface, cutoff, refinement
// threshold; transmittance, near side; near horizon, outside). Each output
// row is PROBE_UNWARP_OUTPUTS floats: inscatter, level, transmittance,
// decision.

#import common::unwarp

@group(1) @binding(0) var<storage, read> inputs: array<vec4<f32>>;
@group(1) @binding(1) var<storage, read_write> outputs: array<f32>;

@compute @workgroup_size(PROBE_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&inputs) / PROBE_UNWARP_ROWS {
        return;
    }
    let base = i * PROBE_UNWARP_ROWS;
    var samples: array<UnwarpSample, 4>;
    for (var k = 0u; k < 4u; k += 1u) {
        let a = inputs[base + 3u * k];
        let b = inputs[base + 3u * k + 1u];
        let c = inputs[base + 3u * k + 2u];
        samples[k] = UnwarpSample(a.xyz, a.w, b.xyz, b.w, c.x, c.y, c.z, u32(c.w));
    }
    let a = inputs[base + 12u];
    let b = inputs[base + 13u];
    let c = inputs[base + 14u];
    let p = UnwarpPixel(a.x, a.y, b.xyz, a.z, a.w, u32(b.w), c.x > 0.5, c.y > 0.5);
    let r = blend_unwarp_samples(p, samples);
    let o = i * PROBE_UNWARP_OUTPUTS;
    outputs[o] = r.inscatter.x;
    outputs[o + 1u] = r.inscatter.y;
    outputs[o + 2u] = r.inscatter.z;
    outputs[o + 3u] = r.level;
    outputs[o + 4u] = r.transmittance.x;
    outputs[o + 5u] = r.transmittance.y;
    outputs[o + 6u] = r.transmittance.z;
    outputs[o + 7u] = f32(r.decision);
}

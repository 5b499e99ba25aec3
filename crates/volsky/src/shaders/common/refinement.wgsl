// Sample refinement's tests (Tan et al. 2020, after Engelhardt and
// Dachsbacher 2010): which epipolar samples are ray-marched. A sample is
// marched at every far.initial_sample_step and at the slice's end, next to
// a depth break (the log lengths of neighbours' rays in the atmosphere
// differing by more than ln(1 + threshold), or one of them invalid), and,
// after the first march, where the in-scattered luminance of its two
// marched neighbours differs by more than ln(1 + threshold) in log.
// Twin: far::refinement. Entry files: far/refine.wgsl, far/refine_inscatter.wgsl.

#import common::math

// REFINE_INVALID_LOG_LENGTH (constants.rs) stands for an invalid sample's
// log length.

fn is_valid_log_length(log_length: f32) -> bool {
    return log_length > 0.5 * REFINE_INVALID_LOG_LENGTH;
}

fn is_depth_break(a: f32, b: f32, log_threshold: f32) -> bool {
    if is_valid_log_length(a) != is_valid_log_length(b) {
        return true;
    }
    return is_valid_log_length(a) && abs(a - b) > log_threshold;
}

// A sample of the initial, regular set: every `step`, and the last of `n`.
fn is_initial_sample(k: u32, n: u32, step: u32) -> bool {
    return k % step == 0u || k == n - 1u;
}

// Whether two marched neighbours' in-scattering straddle a shaft's edge.
fn is_inscatter_break(a: vec3<f32>, b: vec3<f32>, log_threshold: f32) -> bool {
    // Kept positive for the log.
    let la = max(luminance(a), 1e-12);
    let lb = max(luminance(b), 1e-12);
    return abs(log(la) - log(lb)) > log_threshold;
}

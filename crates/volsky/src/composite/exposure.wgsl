// Compute pass, one workgroup: the frame's log-average luminance from the
// composite's per-workgroup sums, and the exposure it is shown at: metered
// (frame.auto_exposure 1) or the fixed factor. Rust: composite::Composite;
// twin: reference::tonemap::resolve_exposure.

#import common::types
#import common::bindings
#import common::tonemap

@group(1) @binding(0) var<storage, read> log_luminance_sums: array<f32>;
@group(1) @binding(1) var<storage, read_write> exposure_result: ExposureResult;

var<workgroup> partial_sums: array<f32, EXPOSURE_WORKGROUP_SIZE>;

@compute @workgroup_size(EXPOSURE_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(local_invocation_index) local: u32) {
    let count = arrayLength(&log_luminance_sums);
    var sum = 0.0;
    for (var i = local; i < count; i += EXPOSURE_WORKGROUP_SIZE) {
        sum += log_luminance_sums[i];
    }
    partial_sums[local] = sum;
    workgroupBarrier();
    for (var stride = EXPOSURE_WORKGROUP_SIZE / 2u; stride > 0u; stride = stride / 2u) {
        if local < stride {
            partial_sums[local] += partial_sums[local + stride];
        }
        workgroupBarrier();
    }
    if local == 0u {
        let pixels = frame.viewport_size.x * frame.viewport_size.y;
        let l_avg = exp(partial_sums[0] / pixels);
        var ev100: f32;
        var exposure: f32;
        if frame.auto_exposure == 1u {
            ev100 = metered_ev100(
                l_avg,
                frame.exposure_compensation_ev,
                frame.auto_exposure_min_ev100,
                frame.auto_exposure_max_ev100,
            );
            exposure = exposure_from_ev100(ev100);
        } else {
            exposure = frame.exposure;
            ev100 = ev100_from_exposure(exposure);
        }
        exposure_result = ExposureResult(exposure, ev100, l_avg, 0.0);
    }
}

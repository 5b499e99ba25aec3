// Compute pass, one workgroup per slice: sample refinement. Samples every
// far.initial_sample_step are ray-marched, and so is every sample next to a
// depth break (the lengths of neighbours' rays in the atmosphere differing by
// more than the relative refinement threshold). Every other sample records the nearest
// ray-marched samples on each side to interpolate from. The slice's depths
// and marks live in workgroup memory; each thread handles samples
// lid, lid + REFINE_WORKGROUP_SIZE, ... Rust: far::Far.

#import common::types
#import common::epipolar
#import common::refinement

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var epipolar_coordinates: texture_2d<f32>;
@group(1) @binding(2) var interpolation_source: texture_storage_2d<rgba32uint, write>;
@group(1) @binding(3) var<storage, read_write> march_list: array<u32>;
@group(1) @binding(4) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;

// Log lengths of the samples' rays in the atmosphere,
// REFINE_INVALID_LOG_LENGTH where invalid.
var<workgroup> log_lengths: array<f32, MAX_SAMPLES_PER_SLICE>;
var<workgroup> marked: array<u32, MAX_SAMPLES_PER_SLICE>;

@compute @workgroup_size(REFINE_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let slice = wid.x;
    let n = far.samples_per_slice;
    for (var k = lid.x; k < n; k += REFINE_WORKGROUP_SIZE) {
        let coords = textureLoad(epipolar_coordinates, vec2<u32>(k, slice), 0);
        log_lengths[k] = select(REFINE_INVALID_LOG_LENGTH, coords.w, is_valid_sample(coords));
    }
    workgroupBarrier();
    let threshold = log(1.0 + far.refinement_threshold);
    for (var k = lid.x; k < n; k += REFINE_WORKGROUP_SIZE) {
        let d = log_lengths[k];
        let valid = is_valid_log_length(d);
        var m = valid && is_initial_sample(k, n, far.initial_sample_step);
        if valid && k > 0u && is_depth_break(log_lengths[k - 1u], d, threshold) {
            m = true;
        }
        if valid && k + 1u < n && is_depth_break(d, log_lengths[k + 1u], threshold) {
            m = true;
        }
        marked[k] = select(0u, 1u, m);
    }
    workgroupBarrier();
    var marched = 0u;
    var interpolated = 0u;
    for (var k = lid.x; k < n; k += REFINE_WORKGROUP_SIZE) {
        var source = vec4<u32>(k, k, KIND_INVALID, 0u);
        if is_valid_log_length(log_lengths[k]) {
            if marked[k] != 0u {
                let initial = is_initial_sample(k, n, far.initial_sample_step);
                source.z = select(KIND_REFINED, KIND_INITIAL, initial);
                let slot = atomicAdd(&counters[COUNTER_RAY_MARCHED], 1u);
                march_list[slot] = slice * n + k;
            } else {
                // Multiples of the initial step are marked, so both scans are short.
                var left = k;
                while left > 0u && marked[left] == 0u && is_valid_log_length(log_lengths[left - 1u]) {
                    left -= 1u;
                }
                var right = k;
                while right + 1u < n && marked[right] == 0u && is_valid_log_length(log_lengths[right + 1u]) {
                    right += 1u;
                }
                if marked[left] == 0u {
                    left = right;
                }
                if marked[right] == 0u {
                    right = left;
                }
                source = vec4<u32>(left, right, KIND_INTERPOLATED, 0u);
                interpolated += 1u;
            }
        }
        textureStore(interpolation_source, vec2<u32>(k, slice), source);
    }
    atomicAdd(&counters[COUNTER_INTERPOLATED], interpolated);
}

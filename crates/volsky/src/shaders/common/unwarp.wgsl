// The unwarp's blend of one pixel from the epipolar samples around it, and
// its decision: blended, the nearer slice's samples alone, nothing (a ray
// that misses the atmosphere), or a march of its own (the fallback pass).
// Twin: far::unwarp::blend_unwarp_samples. The entry file (far/unwarp.wgsl)
// only reads the four samples and writes the result.
//
// Each sample's weight is its bilinear weight across the slices and along
// its slice, times a bilateral weight on the rays' log lengths in the
// atmosphere (squared; zero beyond `cutoff`), and samples whose ray ends
// otherwise (sky against surface) are skipped. Each is first carried to the
// pixel's ray: on surfaces as along a homogeneous ray (carried_inscatter),
// in the sky at equal in-scattering per unit opacity, the pixel's own
// (exact) opacity. A sky sample never stands in for a surface pixel, nor the
// reverse: along the planet's limb their lengths can match while their
// in-scattering does not. On surfaces the homogeneous carry did better:
// 1080p default view 0.00259 with it, 0.00303 with the opacity carry
// everywhere; this split measured 0.00256 there, and on the 320x180 sweep
// (seed 1) a median of 0.0023 against 0.0025.

#import common::math
#import common::scattering

// UNWARP_MIN_TOTAL_WEIGHT (constants.rs) is the least bilateral support
// that a pixel blends with.

// The decisions of blend_unwarp_samples.
const UNWARP_BLENDED: u32 = 0u;
const UNWARP_NEAR_SLICE: u32 = 1u;
const UNWARP_OUTSIDE: u32 = 2u;
const UNWARP_FALLBACK: u32 = 3u;

// One of the (up to) four epipolar samples around a pixel: slice side 0 or
// 1 (the nearer is `UnwarpPixel::near_side`), then the two along it.
struct UnwarpSample {
    inscatter: vec3<f32>,
    // The sample's tree level (its inscatter alpha).
    level: f32,
    transmittance: vec3<f32>,
    // 1 for a ray that ends on a surface, 0 for sky (its transmittance alpha).
    surface: f32,
    // ln of the sample's ray length in the atmosphere (its coordinates' w).
    log_length: f32,
    // The bilinear weight across slices; 0 for a slice that gives none.
    w_slice: f32,
    // The bilinear weight along the slice; 0 for no sample.
    w_sample: f32,
    side: u32,
}

// What the pixel itself knows.
struct UnwarpPixel {
    log_length: f32,
    // 1 on a surface, 0 for sky.
    surface: f32,
    // The pixel's own transmittance, from the optical depth table.
    transmittance: vec3<f32>,
    // Bilateral cutoff on the log-length ratio.
    cutoff: f32,
    // far.pixel_refinement_threshold (0 off).
    refinement_threshold: f32,
    near_side: u32,
    // Its ray within the band along the planet's horizon.
    near_horizon: bool,
    // Its ray misses the atmosphere (nothing to march).
    outside: bool,
}

struct UnwarpResult {
    inscatter: vec3<f32>,
    level: f32,
    transmittance: vec3<f32>,
    decision: u32,
}

fn blend_unwarp_samples(p: UnwarpPixel, samples: array<UnwarpSample, 4>) -> UnwarpResult {
    var l = vec3<f32>(0.0);
    var total = 0.0;
    var level = 0.0;
    var lum_min = 3.0e38;
    var lum_max = 0.0;
    // The nearer slice's own share: its samples alone, should the two
    // slices disagree where that slice's samples agree.
    var l_near = vec3<f32>(0.0);
    var total_near = 0.0;
    var level_near = 0.0;
    var near_min = 3.0e38;
    var near_max = 0.0;
    var w_near_slice = 0.0;
    for (var i = 0u; i < 4u; i += 1u) {
        let s = samples[i];
        if s.w_slice <= 0.0 || s.w_sample <= 0.0 {
            continue;
        }
        let log_ratio = p.log_length - s.log_length;
        let w_depth = max(0.0, 1.0 - abs(log_ratio) / p.cutoff);
        if w_depth <= 0.0 {
            continue;
        }
        let w = s.w_slice * s.w_sample * w_depth * w_depth;
        if s.surface != p.surface {
            continue;
        }
        let carried = select(carried_inscatter(CarrySource(s.inscatter, s.transmittance), exp(log_ratio)),
            s.inscatter * (1.0 - p.transmittance), p.surface == 0.0);
        l += w * carried;
        let y = luminance(carried);
        lum_min = min(lum_min, y);
        lum_max = max(lum_max, y);
        level += w * s.level;
        total += w;
        if s.side == p.near_side {
            l_near += w * carried;
            near_min = min(near_min, y);
            near_max = max(near_max, y);
            level_near += w * s.level;
            total_near += w;
            w_near_slice = s.w_slice;
        }
    }
    // Refinement at the pixels: neighbours that disagree.
    let disagree = p.refinement_threshold > 0.0 && lum_max > lum_min * (1.0 + p.refinement_threshold) && lum_max > 0.0;
    // Where the two slices disagree but the nearer one's samples agree,
    // those samples stand for the pixel. The fallback march would give the
    // same across the slices: it walks the nearer slice's tree, so its
    // shadows are that slice's; along the slice its samples agree.
    let near_agrees = near_max <= near_min * (1.0 + p.refinement_threshold)
        && total_near >= UNWARP_MIN_TOTAL_WEIGHT * w_near_slice && w_near_slice > 0.0;
    if total >= UNWARP_MIN_TOTAL_WEIGHT && !p.near_horizon && !disagree {
        return UnwarpResult(l / total, level / total, p.transmittance, UNWARP_BLENDED);
    }
    if total >= UNWARP_MIN_TOTAL_WEIGHT && !p.near_horizon && near_agrees {
        return UnwarpResult(l_near / total_near, level_near / total_near, p.transmittance, UNWARP_NEAR_SLICE);
    }
    if p.outside {
        return UnwarpResult(vec3<f32>(0.0), -1.0, vec3<f32>(1.0), UNWARP_OUTSIDE);
    }
    return UnwarpResult(vec3<f32>(0.0), -1.0, vec3<f32>(1.0), UNWARP_FALLBACK);
}

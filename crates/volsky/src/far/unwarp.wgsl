// Compute pass: back to the screen. Each pixel finds the two slices around it
// and, on each, the two samples around its projection; it blends their
// in-scattering with bilinear weights times a bilateral weight on the rays'
// lengths in the atmosphere (log ratio, zero beyond twice the refinement
// threshold), skipping samples whose ray ends otherwise (sky against
// surface), each sample first carried to the pixel's ray: on surfaces as
// along a homogeneous ray (carried_inscatter), in the sky at equal
// in-scattering per unit opacity. Shadows do not change transmittance, so
// the pixel's own comes exact from the optical depth table
// (get_far_ray_transmittance) rather than from its neighbours. A pixel goes
// on the fallback list (counted), which the fallback pass ray-marches, when
// it is left with too little weight (MIN_TOTAL_WEIGHT), lies in the band
// along the planet's horizon, or its samples disagree (far.pixel_refinement_threshold)
// and those of the nearer slice disagree among themselves too; where only
// the two slices disagree, the nearer slice's samples stand alone (at
// 1080p this halved the horizon scene's fallback pixels, 17 752 to 8 906,
// and cut its tree nodes 28 %; every bench scene's FLIP equal to five
// digits). Rust: far::Far.

#import common::types
#import common::math
#import common::bindings
#import common::ray
#import common::epipolar
#import common::scattering
#import common::sky_view

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var scene_distance: texture_2d<f32>;
@group(1) @binding(2) var epipolar_coordinates: texture_2d<f32>;
@group(1) @binding(3) var epipolar_inscatter: texture_2d<f32>;
@group(1) @binding(4) var epipolar_transmittance: texture_2d<f32>;
@group(1) @binding(5) var inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(6) var transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(7) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;
@group(1) @binding(8) var<storage, read_write> fallback_list: array<u32>;
@group(1) @binding(10) var<storage, read> slice_records: array<SliceRecord>;
@group(1) @binding(11) var sky_view_lut: texture_2d<f32>;

// A pixel whose neighbours give it less bilateral support than a quarter of
// one matching sample marches its own ray. Measured: from orbit, mean FLIP
// against brute force 0.0157 at 1e-3, 0.0127 here (3 % of the pixels
// marched), 0.0097 at 0.5; on the default scene at 1080p 63, 568 and 4036
// fallback pixels.
const MIN_TOTAL_WEIGHT: f32 = 0.25;

// Sky-view pixels of this workgroup, counted once per workgroup: one
// global atomic per pixel would serialise whole-sky frames.
var<workgroup> sky_view_pixels: atomic<u32>;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    if local == 0u {
        atomicStore(&sky_view_pixels, 0u);
    }
    workgroupBarrier();
    if unwarp_pixel(id) {
        atomicAdd(&sky_view_pixels, 1u);
    }
    workgroupBarrier();
    if local == 0u {
        let n = atomicLoad(&sky_view_pixels);
        if n > 0u {
            atomicAdd(&counters[COUNTER_SKY_VIEW_PIXELS], n);
        }
    }
}

// One pixel: true where the sky-view table served it.
fn unwarp_pixel(id: vec3<u32>) -> bool {
    let size = vec2<u32>(far.screen_size);
    if id.x >= size.x || id.y >= size.y {
        return false;
    }
    let pixel = vec2<f32>(id.xy) + 0.5;
    let dir = camera_ray_direction(frame, pixel);
    let surface_distance = textureLoad(scene_distance, id.xy, 0).x;
    let extent = far_ray_extent(atmosphere, frame.planet_center, dir, far.start_distance, surface_distance);
    let pixel_surface = select(0.0, 1.0, surface_distance > 0.0);
    let start_distance = extent.x;
    let end_distance = extent.y;
    let log_length = log(max(end_distance - start_distance, 1e-3));
    let cutoff = 2.0 * log(1.0 + far.refinement_threshold);
    let t_pixel = get_far_ray_transmittance(atmosphere, optical_depth_lut, frame.planet_center, dir,
        start_distance, end_distance);
    // A sky pixel that no terrain shadow can reach takes the sky-view
    // table's sky along its own ray (tree level -1: none decided).
    if surface_distance <= 0.0 && sky_view_serves(far.sky_view, dir) {
        let f = sky_view_frame(far);
        textureStore(inscatter, id.xy, vec4<f32>(get_sky_view_inscatter(sky_view_lut, f, dir), -1.0));
        textureStore(transmittance, id.xy, vec4<f32>(t_pixel, 1.0));
        return true;
    }
    let s = pixel_slice_coordinate(far, pixel);
    let s0 = floor(s);
    var l = vec3<f32>(0.0);
    var t = vec3<f32>(1.0);
    var total = 0.0;
    var level = 0.0;
    var lum_min = 3.0e38;
    var lum_max = 0.0;
    // The nearer slice's own share: its samples alone, should the two
    // slices disagree where that slice's samples agree.
    let near_side = select(0u, 1u, s - s0 > 0.5);
    var l_near = vec3<f32>(0.0);
    var total_near = 0.0;
    var level_near = 0.0;
    var near_min = 3.0e38;
    var near_max = 0.0;
    var w_near_slice = 0.0;
    for (var side = 0u; side < 2u; side += 1u) {
        let slice_f = s0 + f32(side);
        // Wrapped into 0 .. slices - 1; the float wrap can round up to
        // `slices` itself, which is slice 0. A select, not `%`: lavapipe
        // divides integers lane by lane.
        let wrapped = u32(slice_f - floor(slice_f / f32(far.slices)) * f32(far.slices));
        let slice = select(wrapped, wrapped - far.slices, wrapped >= far.slices);
        let w_slice = select(1.0 - (s - s0), s - s0, side == 1u);
        let ends = slice_ends_from_record(slice_records[slice]);
        if !ends.valid || w_slice <= 0.0 {
            continue;
        }
        let x = pixel_sample_coordinate(far, ends, pixel).x;
        if x < -0.5 || x > f32(far.samples_per_slice) - 0.5 {
            continue;
        }
        let xc = clamp(x, 0.0, f32(far.samples_per_slice - 1u));
        let k0 = u32(floor(xc));
        let k1 = min(k0 + 1u, far.samples_per_slice - 1u);
        let wk = xc - floor(xc);
        for (var j = 0u; j < 2u; j += 1u) {
            let k = select(k0, k1, j == 1u);
            let w_sample = select(1.0 - wk, wk, j == 1u);
            let coords = textureLoad(epipolar_coordinates, vec2<u32>(k, slice), 0);
            if !is_valid_sample(coords) || w_sample <= 0.0 {
                continue;
            }
            let log_ratio = log_length - coords.w;
            let w_depth = max(0.0, 1.0 - abs(log_ratio) / cutoff);
            if w_depth <= 0.0 {
                continue;
            }
            let w = w_slice * w_sample * w_depth * w_depth;
            let t_sample = textureLoad(epipolar_transmittance, vec2<u32>(k, slice), 0);
            // A sky sample never stands in for a surface pixel, nor the
            // reverse: along the planet's limb their lengths can match while
            // their in-scattering does not.
            if t_sample.a != pixel_surface {
                continue;
            }
            let inscatter_level = textureLoad(epipolar_inscatter, vec2<u32>(k, slice), 0);
            // A sky sample keeps its in-scattering per unit opacity and takes
            // the pixel's own (exact) opacity: the sky's steep parts, such as
            // the band along the horizon, come with the opacity. On surfaces
            // the homogeneous carry did better: 1080p default view 0.00259
            // with it, 0.00303 with the opacity carry everywhere; this split
            // measured 0.00256 there, and on the 320x180 sweep (seed 1) a
            // median of 0.0023 against 0.0025.
            let carried = select(carried_inscatter(CarrySource(inscatter_level.rgb, t_sample.rgb), exp(log_ratio)),
                inscatter_level.rgb * (1.0 - t_pixel), pixel_surface == 0.0);
            l += w * carried;
            let y = luminance(carried);
            lum_min = min(lum_min, y);
            lum_max = max(lum_max, y);
            level += w * inscatter_level.a;
            total += w;
            if side == near_side {
                l_near += w * carried;
                near_min = min(near_min, y);
                near_max = max(near_max, y);
                level_near += w * inscatter_level.a;
                total_near += w;
                w_near_slice = w_slice;
            }
        }
    }
    // Alphas for the debug views: inscatter.a the tree level, transmittance.a
    // 2 for fallback pixels.
    var fallback = 1.0;
    // Near the planet's horizon: the view zenith's cosine in the band.
    let mu = -dot(dir, frame.planet_center) / length(frame.planet_center);
    let near_horizon = mu > far.horizon_mu_min && mu < far.horizon_mu_max;
    // Refinement at the pixels: neighbours that disagree (far.pixel_refinement_threshold).
    let disagree = far.pixel_refinement_threshold > 0.0 && lum_max > lum_min * (1.0 + far.pixel_refinement_threshold) && lum_max > 0.0;
    // Where the two slices disagree but the nearer one's samples agree,
    // those samples stand for the pixel. The fallback march would give the
    // same across the slices: it walks the nearer slice's tree, so its
    // shadows are that slice's; along the slice its samples agree.
    let near_agrees = near_max <= near_min * (1.0 + far.pixel_refinement_threshold)
        && total_near >= MIN_TOTAL_WEIGHT * w_near_slice && w_near_slice > 0.0;
    if total >= MIN_TOTAL_WEIGHT && !near_horizon && !disagree {
        l /= total;
        level /= total;
        t = t_pixel;
    } else if total >= MIN_TOTAL_WEIGHT && !near_horizon && near_agrees {
        l = l_near / total_near;
        level = level_near / total_near;
        t = t_pixel;
    } else if end_distance <= start_distance {
        // The ray misses the atmosphere (space): nothing to march (t is 1).
        l = vec3<f32>(0.0);
        level = -1.0;
    } else {
        // Marched by the fallback pass, which overwrites this placeholder.
        fallback = 2.0;
        level = -1.0;
        let slot = atomicAdd(&counters[COUNTER_FALLBACK_PIXELS], 1u);
        fallback_list[slot] = id.y * size.x + id.x;
    }
    textureStore(inscatter, id.xy, vec4<f32>(l, level));
    textureStore(transmittance, id.xy, vec4<f32>(t, fallback));
    return false;
}

// Compute pass: back to the screen. Each pixel finds the two slices around it
// and, on each, the two samples around its projection, and blends them
// (common::unwarp, whose header gives the weights and the carry; twin
// far::unwarp). Shadows do not change transmittance, so the pixel's own
// comes exact from the optical depth table, behind a near level with the
// fog's and the split's blend zone (common::far_march::far_transmittance),
// rather than from its neighbours. A pixel goes on the fallback list
// (counted), which the fallback pass ray-marches, when it is left with too
// little weight, lies in the band along the planet's horizon, or its
// samples disagree (far.pixel_refinement_threshold) and those of the nearer
// slice disagree among themselves too; where only the two slices disagree,
// the nearer slice's samples stand alone (at 1080p this halved the horizon
// scene's fallback pixels, 17 752 to 8 906, and cut its tree nodes 28 %;
// every bench scene's FLIP equal to five digits). Rust: far::Far.

#import common::types
#import common::math
#import common::bindings
#import common::ray
#import common::epipolar
#import common::scattering
#import common::sky_view
#import common::unwarp
#import common::far_march
#import common::table_count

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

// Sky-view pixels of this workgroup, counted once per workgroup: one
// global atomic per pixel would serialise whole-sky frames.
var<workgroup> sky_view_pixels: atomic<u32>;

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    unwarp_workgroup(id, local);
    add_table_reads(local);
}

fn unwarp_workgroup(id: vec3<u32>, local: u32) {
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
    let t_pixel = far_transmittance(far.fog, dir, start_distance, end_distance);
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
    let empty = UnwarpSample(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, 0.0, 0.0, 0.0, 0u);
    var samples = array<UnwarpSample, 4>(empty, empty, empty, empty);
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
            let coords = textureLoad(epipolar_coordinates, vec2<u32>(k, slice), 0);
            if !is_valid_sample(coords) {
                continue;
            }
            let inscatter_level = textureLoad(epipolar_inscatter, vec2<u32>(k, slice), 0);
            let t_sample = textureLoad(epipolar_transmittance, vec2<u32>(k, slice), 0);
            samples[2u * side + j] = UnwarpSample(inscatter_level.rgb, inscatter_level.a, t_sample.rgb, t_sample.a,
                coords.w, w_slice, select(1.0 - wk, wk, j == 1u), side);
        }
    }
    // Near the planet's horizon: the view zenith's cosine in the band.
    let mu = -dot(dir, frame.planet_center) / length(frame.planet_center);
    let p = UnwarpPixel(log_length, pixel_surface, t_pixel, cutoff, far.pixel_refinement_threshold,
        select(0u, 1u, s - s0 > 0.5), mu > far.horizon_mu_min && mu < far.horizon_mu_max,
        end_distance <= start_distance);
    let r = blend_unwarp_samples(p, samples);
    // Alphas for the debug views: inscatter.a the tree level, transmittance.a
    // 2 for fallback pixels (marked by the fallback pass, which overwrites
    // this placeholder).
    var fallback = 1.0;
    if r.decision == UNWARP_FALLBACK {
        fallback = 2.0;
        let slot = atomicAdd(&counters[COUNTER_FALLBACK_PIXELS], 1u);
        fallback_list[slot] = id.y * size.x + id.x;
    }
    textureStore(inscatter, id.xy, vec4<f32>(r.inscatter, r.level));
    textureStore(transmittance, id.xy, vec4<f32>(r.transmittance, fallback));
    return false;
}

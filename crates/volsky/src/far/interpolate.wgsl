// Compute pass: every valid sample of every slice gets in-scattering,
// ray-marched or interpolated linearly (in screen distance along the slice)
// between its nearest ray-marched neighbours, each first carried to this
// sample's ray (neighbour_inscatter), and its transmittance from the
// optical depth table; both are stored as the unwarp's CarrySource, with
// whether the ray ends on a surface. Rust: far::Far.
//
// The carry. A surface sample in volsky's far level alone (no near level
// in front, not a baseline's pipeline), seen from inside the atmosphere,
// takes a marched neighbour's in-scattering plus, or less, the stretch
// between the two rays' ends at the air's source at its own end
// (carry_by_source, air_source), lit by the sun's visibility there from
// the slice's tree (end_visibility). The rest keeps the homogeneous carry (carry_scattering, by the ratio of the
// rays' lengths). Terrain seen from above is where this matters: its rays
// descend into the dense, Mie-rich air near the ground, whose source is
// not the ray's mean, and neighbouring rays end at heights that differ by
// the relief. Measured at 1920x1080 against 512-step brute force (mean
// FLIP, llvmpipe), homogeneous carry first: default 0.00230 -> 0.00222,
// side-lit 0.00236 -> 0.00201, sun-behind 0.00076 -> 0.00079,
// high-altitude 0.00254 -> 0.00197, high-sun 0.00074 -> 0.00074, with the
// same rays marched. Not kept: the stretch from the difference of the two
// rays' table transmittances (sun-behind 0.00094, high-sun 0.00085: on
// short rays the table's interpolation swamps that difference); the sky's
// samples at equal in-scattering per unit opacity (worse in sun-behind's
// sky); an unshadowed source (default 0.00241); the slant through the
// layers down to the neighbour's end height carried as homogeneous and
// only the rest by the source (default 0.00259, high-sun 0.00087).

#import common::types
#import common::bindings
#import common::ray
#import common::epipolar
#import common::scattering
#import common::sample_source
#import common::far_march
#import common::multiple_scattering
#import common::table_count

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var interpolation_source: texture_2d<u32>;
@group(1) @binding(2) var marched_inscatter: texture_2d<f32>;
@group(1) @binding(3) var marched_transmittance: texture_2d<f32>;
@group(1) @binding(4) var epipolar_inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(5) var epipolar_transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(6) var epipolar_coordinates: texture_2d<f32>;
@group(1) @binding(7) var inscatter_marks: texture_2d<u32>;
@group(1) @binding(8) var<storage, read> shadow_lines: array<ShadowLine>;
@group(1) @binding(9) var minmax_tree: texture_2d<f32>;
@group(1) @binding(10) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;

fn sample_u(far: FarParams, k: u32) -> f32 {
    return epipolar_u_from_x(f32(k) / f32(far.samples_per_slice - 1u));
}

// This sample's ray as the carry needs it: its ray length's log, its
// transmittance, whether it carries by the source (it ends on a surface,
// seen from inside the atmosphere), and there the air as a source.
struct CarryTarget {
    log_length: f32,
    transmittance: vec3<f32>,
    by_source: bool,
    source: AirSource,
}

// true in the pipelines whose surface samples carry by the air's source
// (the header): volsky's far level without a near level in front.
fn carries_by_source() -> bool {
    return !FAR_BEHIND_NEAR && !FAR_PER_STEP && !FAR_RECTIFIED;
}

// The sun's visibility at the end of a sample's ray on a surface: the lit
// fraction, from its slice's tree, of the ray's last 1 % (a point's
// SECTION_POINT_LEAVES where that is shorter), counted as the march counts
// its walks. Where the terrain's shadow covers the air near the ground,
// the stretch between two rays' ends is dark.
fn end_visibility(dir: vec3<f32>, d: f32, slice: u32, counts: ptr<function, TreeCounters>) -> f32 {
    var cache: NodeCache;
    cache.valid = false;
    let a = shadow_map_coords(frame, dir * (0.99 * d));
    let b = shadow_map_coords(frame, dir * d);
    return tree_lit_fraction(slice_tree(far, shadow_lines[slice], slice), minmax_tree, a.xyz, b.xyz, &cache, counts);
}

fn neighbour_inscatter(at: vec2<u32>, own: CarryTarget) -> vec3<f32> {
    var s: Scattering;
    s.inscatter = textureLoad(marched_inscatter, at, 0).rgb;
    s.transmittance = textureLoad(marched_transmittance, at, 0).rgb;
    let log_length = textureLoad(epipolar_coordinates, at, 0).w;
    if own.by_source {
        return carry_by_source(s.inscatter, s.transmittance, own.transmittance, own.source.j, own.source.sigma_t,
            exp(own.log_length) - exp(log_length));
    }
    return carry_scattering(s, exp(own.log_length - log_length)).inscatter;
}

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    interpolate_sample(id);
    add_table_reads(local_index);
}

fn interpolate_sample(id: vec3<u32>) {
    let k = id.x;
    let slice = id.y;
    if k >= far.samples_per_slice || slice >= far.slices {
        return;
    }
    let source = sample_source(interpolation_source, inscatter_marks, k, slice);
    var inscatter = vec3<f32>(0.0);
    var level = -1.0;
    var transmittance = vec3<f32>(1.0);
    var surface = 0.0;
    if source.z != 0u {
        let l = vec2<u32>(source.x, slice);
        let r = vec2<u32>(source.y, slice);
        var w = 0.0;
        if source.y != source.x {
            w = (sample_u(far, k) - sample_u(far, source.x)) / (sample_u(far, source.y) - sample_u(far, source.x));
        }
        let coords = textureLoad(epipolar_coordinates, vec2<u32>(k, slice), 0);
        let dir = camera_ray_direction(frame, coords.xy);
        let seg = get_ray_segment(atmosphere, frame.planet_center, vec3<f32>(0.0), dir);
        let t_start = max(seg.t_start, far.start_distance);
        // With fog, the fog's along the ray is in it, as in the unwarp's
        // pixels' (a table-only T here made sky pixels in fog too bright:
        // their in-scattering per unit opacity came out of 1 - T_table).
        transmittance = far_transmittance(far.fog, dir, t_start, coords.z);
        // Whether the ray ends on a surface (terrain or the planet's sphere)
        // rather than leaving the atmosphere: unwarp blends like with like.
        surface = select(1.0, 0.0, !seg.hits_ground && coords.z >= 0.9999 * seg.t_end);
        // From outside the atmosphere (a camera in orbit) neighbouring rays'
        // lengths in the air differ by where they enter it and by their
        // slant through all of it, not by a stretch at their ends: the
        // homogeneous carry stays (sweep seed 1 at 320x180, its three views
        // from 170 to 310 km up: 0.0036 to 0.0038 with it, 0.0049 to 0.0055
        // with the source's).
        // A marched sample takes its own result, with nothing to carry.
        let marched = source.x == k && source.y == k;
        let by_source = carries_by_source() && surface > 0.0 && seg.t_start <= 0.0 && !marched;
        var own = CarryTarget(coords.w, transmittance, by_source, AirSource(vec3<f32>(0.0), vec3<f32>(0.0)));
        if own.by_source {
            var counts = tree_counters();
            let visibility = end_visibility(dir, coords.z, slice, &counts);
            own.source = air_source(atmosphere, optical_depth_lut, multiple_scattering_lut,
                dir * coords.z - frame.planet_center, frame.sun_direction, dir, visibility);
            if counts.nodes_visited > 0u {
                atomicAdd(&counters[COUNTER_TREE_NODES_VISITED], counts.nodes_visited);
            }
            if counts.shadow_map_fetches > 0u {
                atomicAdd(&counters[COUNTER_SHADOW_MAP_FETCHES], counts.shadow_map_fetches);
            }
        }
        inscatter = mix(neighbour_inscatter(l, own), neighbour_inscatter(r, own), w);
        level = mix(textureLoad(marched_inscatter, l, 0).a, textureLoad(marched_inscatter, r, 0).a, w);
    }
    // Stored prepared for the unwarp, which carries each sample to every
    // pixel around it (CarrySource).
    let c = carry_source(Scattering(inscatter, transmittance));
    textureStore(epipolar_inscatter, vec2<u32>(k, slice), vec4<f32>(c.per_opacity, level));
    textureStore(epipolar_transmittance, vec2<u32>(k, slice), vec4<f32>(c.log2_transmittance, surface));
}

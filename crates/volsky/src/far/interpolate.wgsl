// Compute pass: every valid sample of every slice gets in-scattering,
// ray-marched or interpolated linearly (in screen distance along the slice)
// between its nearest ray-marched neighbours, each first carried to this
// sample's ray length (carry_scattering), and its transmittance from the
// optical depth table; both are stored as the unwarp's CarrySource, with
// whether the ray ends on a surface. Rust: far::Far.

#import common::types
#import common::bindings
#import common::ray
#import common::epipolar
#import common::scattering
#import common::sample_source
#import common::far_march
#import common::table_count

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var interpolation_source: texture_2d<u32>;
@group(1) @binding(2) var marched_inscatter: texture_2d<f32>;
@group(1) @binding(3) var marched_transmittance: texture_2d<f32>;
@group(1) @binding(4) var epipolar_inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(5) var epipolar_transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(6) var epipolar_coordinates: texture_2d<f32>;
@group(1) @binding(7) var inscatter_marks: texture_2d<u32>;

fn sample_u(far: FarParams, k: u32) -> f32 {
    return epipolar_u_from_x(f32(k) / f32(far.samples_per_slice - 1u));
}

fn neighbour_inscatter(at: vec2<u32>, log_length: f32) -> vec3<f32> {
    var s: Scattering;
    s.inscatter = textureLoad(marched_inscatter, at, 0).rgb;
    s.transmittance = textureLoad(marched_transmittance, at, 0).rgb;
    return carry_scattering(s, exp(log_length - textureLoad(epipolar_coordinates, at, 0).w)).inscatter;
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
        inscatter = mix(neighbour_inscatter(l, coords.w), neighbour_inscatter(r, coords.w), w);
        level = mix(textureLoad(marched_inscatter, l, 0).a, textureLoad(marched_inscatter, r, 0).a, w);
    }
    // Stored prepared for the unwarp, which carries each sample to every
    // pixel around it (CarrySource).
    let c = carry_source(Scattering(inscatter, transmittance));
    textureStore(epipolar_inscatter, vec2<u32>(k, slice), vec4<f32>(c.per_opacity, level));
    textureStore(epipolar_transmittance, vec2<u32>(k, slice), vec4<f32>(c.log2_transmittance, surface));
}

// Compute pass: places the samples of every epipolar slice on the screen and
// records where each one's ray march ends (the scene distance, or the
// atmosphere's exit for sky samples; -1 for samples off the screen or on a
// dropped slice) and the log of its length in the atmosphere (from the
// atmosphere's entry, or the camera inside it, to that end), which is what
// refinement, interpolation and unwarp compare. Texel (k, slice) of
// epipolar_coordinates holds (screen x, screen y, end distance m, log length).
// Rust: far::Far.

#import common::types
#import common::bindings
#import common::ray
#import common::epipolar

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var scene_distance: texture_2d<f32>;
@group(1) @binding(2) var epipolar_coordinates: texture_storage_2d<rgba32float, write>;
@group(1) @binding(6) var<storage, read> slice_records: array<SliceRecord>;

// A surface sample's distance along its own ray, from the four pixel
// centres around it: view-space depth's reciprocal is affine in screen
// space across a plane (the terrain's triangles), so it is interpolated
// bilinearly where all four centres see the same surface (their depths
// within SAME_SURFACE of each other); elsewhere (silhouettes) the pixel's
// own distance `fallback` stands.
fn surface_distance_at(pos: vec2<f32>, dir: vec3<f32>, fallback: f32) -> f32 {
    let forward = camera_ray_direction(frame, 0.5 * far.screen_size);
    let x = pos - 0.5;
    let i0 = vec2<i32>(floor(x));
    let f = x - floor(x);
    let hi = vec2<i32>(far.screen_size) - 1;
    var inv = array<f32, 4>(0.0, 0.0, 0.0, 0.0);
    var lo_z = 3.0e38;
    var hi_z = 0.0;
    for (var c = 0; c < 4; c += 1) {
        let p = clamp(i0 + vec2<i32>(c & 1, c >> 1), vec2<i32>(0), hi);
        let d = textureLoad(scene_distance, vec2<u32>(p), 0).x;
        let z = d * dot(camera_ray_direction(frame, vec2<f32>(p) + 0.5), forward);
        if d <= 0.0 || z <= 0.0 {
            return fallback;
        }
        inv[c] = 1.0 / z;
        lo_z = min(lo_z, z);
        hi_z = max(hi_z, z);
    }
    if hi_z > lo_z * (1.0 + SAME_SURFACE) {
        return fallback;
    }
    let w = mix(mix(inv[0], inv[1], f.x), mix(inv[2], inv[3], f.x), f.y);
    return 1.0 / (w * dot(dir, forward));
}

// Relative depth spread of four pixel centres on one surface.
const SAME_SURFACE: f32 = 0.05;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let k = id.x;
    let slice = id.y;
    if k >= far.samples_per_slice || slice >= far.slices {
        return;
    }
    let ends = slice_ends_from_record(slice_records[slice]);
    let pos = sample_screen_position(far, ends, k);
    var end_distance = -1.0;
    var start_distance = 0.0;
    let on_screen = all(pos >= vec2<f32>(0.0)) && all(pos <= far.screen_size);
    if ends.valid && on_screen {
        let size = vec2<u32>(far.screen_size);
        let pixel = min(vec2<u32>(pos), size - 1u);
        let dir = camera_ray_direction(frame, pos);
        let seg = get_ray_segment(atmosphere, frame.planet_center, vec3<f32>(0.0), dir);
        start_distance = max(seg.t_start, far.start_distance);
        end_distance = textureLoad(scene_distance, pixel, 0).x;
        // Sky, and the planet's sphere: the sample's own exact distance
        // (the ray leaving the atmosphere, or meeting the sphere). The
        // pixel's distance belongs to the pixel's centre, up to 0.7 pixels
        // away, where the sphere seen at a grazing angle is much nearer or
        // farther: marching the sample there drew rings on the sea. A pixel
        // is on the sphere when its distance is the sphere's along its own
        // centre ray (the ground pass computes it so); terrain that stands
        // a little above the sphere keeps its own distance.
        let pixel_seg = get_ray_segment(atmosphere, frame.planet_center, vec3<f32>(0.0),
            camera_ray_direction(frame, vec2<f32>(pixel) + 0.5));
        let on_sphere = pixel_seg.hits_ground && abs(end_distance - pixel_seg.t_end) <= 1e-4 * pixel_seg.t_end;
        if end_distance <= 0.0 || on_sphere {
            end_distance = seg.t_end;
        } else {
            end_distance = surface_distance_at(pos, dir, end_distance);
        }
    }
    let log_length = log(max(end_distance - start_distance, 1e-3));
    textureStore(epipolar_coordinates, vec2<u32>(k, slice), vec4<f32>(pos, end_distance, log_length));
}

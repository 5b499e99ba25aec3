// The caller passes the far level's parameters and its epipolar
// coordinates; frame and atmosphere come from common::bindings.

#import common::types
#import common::bindings
#import common::ray

// The ray of marked sample `entry` (slice * samples_per_slice + k) of the
// march list: its slice and index, its direction and the interval to march.
// Needs the global epipolar_coordinates.
struct MarkedSample {
    slice: u32,
    k: u32,
    dir: vec3<f32>,
    t_start: f32,
    t_end: f32,
}

fn marked_sample(far: FarParams, epipolar_coordinates: texture_2d<f32>, entry: u32) -> MarkedSample {
    var m: MarkedSample;
    m.slice = entry / far.samples_per_slice;
    m.k = entry % far.samples_per_slice;
    let coords = textureLoad(epipolar_coordinates, vec2<u32>(m.k, m.slice), 0);
    m.dir = camera_ray_direction(frame, coords.xy);
    let seg = get_ray_segment(atmosphere, frame.planet_center, vec3<f32>(0.0), m.dir);
    m.t_start = max(seg.t_start, far.start_distance);
    m.t_end = coords.z;
    return m;
}

// Epipolar slice geometry in screen space (pixels, origin top-left, y down).
// Twins: far::epipolar, function by function.

#import common::types

// EPIPOLAR_DENSITY_GAIN and EPIPOLE_MIN_W come from far::epipolar (prelude).

// Kinds of epipolar samples (interpolation_source.z, written by refine.wgsl).
const KIND_INVALID: u32 = 0u;
const KIND_INITIAL: u32 = 1u;
const KIND_REFINED: u32 = 2u;
const KIND_INTERPOLATED: u32 = 3u;

fn perimeter(screen: vec2<f32>) -> f32 {
    return 2.0 * (screen.x + screen.y);
}

fn border_point_from_perimeter(screen: vec2<f32>, p_in: f32) -> vec2<f32> {
    let w = screen.x;
    let h = screen.y;
    let total = perimeter(screen);
    let p = p_in - floor(p_in / total) * total;
    if p < w {
        return vec2<f32>(p, 0.0);
    }
    if p < w + h {
        return vec2<f32>(w, p - w);
    }
    if p < 2.0 * w + h {
        return vec2<f32>(2.0 * w + h - p, h);
    }
    return vec2<f32>(0.0, 2.0 * (w + h) - p);
}

fn perimeter_from_border_point(screen: vec2<f32>, q: vec2<f32>) -> f32 {
    let w = screen.x;
    let h = screen.y;
    let d = array<f32, 4>(abs(q.y), abs(q.x - w), abs(q.y - h), abs(q.x));
    var edge = 0u;
    for (var i = 1u; i < 4u; i += 1u) {
        if d[i] < d[edge] {
            edge = i;
        }
    }
    switch edge {
        case 0u: { return clamp(q.x, 0.0, w); }
        case 1u: { return w + clamp(q.y, 0.0, h); }
        case 2u: { return w + h + clamp(w - q.x, 0.0, w); }
        default: { return 2.0 * w + h + clamp(h - q.y, 0.0, h); }
    }
}

// (t_near, t_far) where origin + t dir crosses the rectangle [0, box]^2.
fn screen_ray_interval(box_size: vec2<f32>, origin: vec2<f32>, dir: vec2<f32>) -> vec2<f32> {
    var t_near = -3.0e38;
    var t_far = 3.0e38;
    for (var a = 0u; a < 2u; a += 1u) {
        if abs(dir[a]) > 1e-12 {
            let t0 = (0.0 - origin[a]) / dir[a];
            let t1 = (box_size[a] - origin[a]) / dir[a];
            t_near = max(t_near, min(t0, t1));
            t_far = min(t_far, max(t0, t1));
        } else if origin[a] < 0.0 || origin[a] > box_size[a] {
            t_near = 3.0e38;
            t_far = -3.0e38;
        }
    }
    return vec2<f32>(t_near, t_far);
}

struct SliceEnds {
    entry: vec2<f32>,
    exit: vec2<f32>,
    valid: bool,
}

// SliceEnds as stored once per slice by the slice_ends pass, for the passes
// that would otherwise recompute them per sample or per pixel.
struct SliceRecord {
    entry: vec2<f32>,
    exit: vec2<f32>,
    valid: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

fn slice_record(ends: SliceEnds) -> SliceRecord {
    return SliceRecord(ends.entry, ends.exit, select(0u, 1u, ends.valid), 0u, 0u, 0u);
}

fn slice_ends_from_record(r: SliceRecord) -> SliceEnds {
    return SliceEnds(r.entry, r.exit, r.valid != 0u);
}

// Direction of the epipolar line through pixel q, away from the epipole:
// q w - (x w, y w). Twin: far::epipolar::epipolar_line_direction.
fn epipolar_line_direction(far: FarParams, q: vec2<f32>) -> vec2<f32> {
    return q * far.epipole_w - far.epipole;
}

fn slice_ends(far: FarParams, slice: u32) -> SliceEnds {
    let exit = border_point_from_perimeter(far.screen_size,
        (f32(slice) + 0.5) / f32(far.slices) * perimeter(far.screen_size));
    // Back from the exit (t = 0) towards the epipole (t = -1 / w).
    let dir = epipolar_line_direction(far, exit);
    let t_near = screen_ray_interval(far.screen_size, exit, dir).x;
    let t_epipole = select(-3.0e38, -1.0 / far.epipole_w, far.epipole_w > EPIPOLE_MIN_W);
    let t_entry = min(max(t_near, t_epipole), 0.0);
    var ends: SliceEnds;
    ends.entry = exit + dir * t_entry;
    let length = distance(exit, ends.entry);
    ends.valid = length >= 1.0;
    let min_length = f32(far.samples_per_slice);
    ends.exit = exit;
    if ends.valid && length < min_length {
        ends.exit = ends.entry + (exit - ends.entry) * (min_length / length);
    }
    return ends;
}

fn epipolar_u_from_x(x: f32) -> f32 {
    let a = EPIPOLAR_DENSITY_GAIN;
    return x * (1.0 - a + a * x);
}

fn epipolar_x_from_u(u: f32) -> f32 {
    let a = EPIPOLAR_DENSITY_GAIN;
    let b = 1.0 - a;
    return (-b + sqrt(b * b + 4.0 * a * max(u, 0.0))) / (2.0 * a);
}

fn sample_screen_position(far: FarParams, ends: SliceEnds, k: u32) -> vec2<f32> {
    let x = f32(k) / f32(far.samples_per_slice - 1u);
    return ends.entry + (ends.exit - ends.entry) * epipolar_u_from_x(x);
}

fn pixel_slice_coordinate(far: FarParams, pixel: vec2<f32>) -> f32 {
    let dir = epipolar_line_direction(far, pixel);
    if length(dir) < 1e-6 * far.epipole_w {
        return 0.0;
    }
    let t_far = screen_ray_interval(far.screen_size, pixel, dir).y;
    let exit = pixel + dir * t_far;
    return perimeter_from_border_point(far.screen_size, exit) / perimeter(far.screen_size)
        * f32(far.slices) - 0.5;
}

// (fractional sample coordinate 0 .. samples - 1, distance from the line in pixels)
fn pixel_sample_coordinate(far: FarParams, ends: SliceEnds, pixel: vec2<f32>) -> vec2<f32> {
    let d = ends.exit - ends.entry;
    let len2 = max(dot(d, d), 1e-12);
    let u = dot(pixel - ends.entry, d) / len2;
    let off_line = length((pixel - ends.entry) - d * u);
    return vec2<f32>(epipolar_x_from_u(u) * f32(far.samples_per_slice - 1u), off_line);
}

// Whether an epipolar_coordinates texel (x, y, end, log length) is a valid
// sample; its w is then the log of its ray's length in the atmosphere.
fn is_valid_sample(coords: vec4<f32>) -> bool {
    return coords.z > 0.0;
}

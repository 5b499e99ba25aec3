//! Epipolar slice geometry in screen space (pixels, origin top-left, y down).
//! Twin of shaders/common/epipolar.wgsl, function by function.
//!
//! Slices fan out from the epipole (the sun's projection, or the antisolar
//! point's when the sun is behind the camera) to exit points spread evenly
//! around the screen border. A slice starts at the epipole when it is on
//! screen, else where the line from the epipole first enters the screen;
//! slices whose line only touches the screen at its exit point are dropped.
//! All camera rays of one slice lie in one plane with the sun direction, so
//! they project onto one line of the orthographic shadow map (the basis of
//! the per-slice 1D min-max tree).

pub use crate::constants::{EPIPOLAR_DENSITY_GAIN, EPIPOLE_MIN_W};
use glam::{DMat4, DVec2, DVec3};

/// Per-frame epipolar setup (tier 3 twin: GpuFar).
#[derive(Debug, Clone, Copy)]
pub struct Epipolar {
    pub screen: DVec2,
    /// The epipole (the sun's projection, or the antisolar point's) in
    /// homogeneous pixel coordinates (x w, y w, w) with w >= 0 and unit
    /// length: w = 0 is a point at infinity, where the sun is perpendicular
    /// to the view and the slices are parallel. Homogeneous so that a
    /// nearly perpendicular sun needs no clamp: every slice's line passes
    /// through the true epipole, so its rays stay in one plane with the sun.
    pub epipole: DVec3,
    /// Whether the epipole is the sun (true) or the antisolar point.
    pub sun_in_front: bool,
    pub slices: u32,
    pub samples_per_slice: u32,
}

impl Epipolar {
    pub fn new(
        clip_from_camera: &DMat4,
        sun_direction: DVec3,
        screen: DVec2,
        slices: u32,
        samples_per_slice: u32,
    ) -> Self {
        let c = *clip_from_camera * sun_direction.extend(0.0);
        // The antisolar point where the sun is behind the camera: the same
        // lines, with w >= 0.
        let sun_in_front = c.w > 0.0;
        let c = if sun_in_front { c } else { -c };
        // Pixels from clip space: x = (x_c / w_c 0.5 + 0.5) W, y = (0.5 - y_c / w_c 0.5) H.
        let h = DVec3::new((0.5 * c.x + 0.5 * c.w) * screen.x, (0.5 * c.w - 0.5 * c.y) * screen.y, c.w);
        let epipole = if h.length() > 0.0 { h.normalize() } else { DVec3::X };
        Self { screen, epipole, sun_in_front, slices, samples_per_slice }
    }

    /// The epipole in pixels where it is finite (None at infinity).
    pub fn epipole_point(&self) -> Option<DVec2> {
        (self.epipole.z > EPIPOLE_MIN_W).then(|| self.epipole.truncate() / self.epipole.z)
    }
}

/// Direction of the epipolar line through pixel `q`, pointing away from the
/// epipole: q w - (x w, y w), which is (q - epipole) w for a finite epipole
/// and the direction away from a point at infinity otherwise.
pub fn epipolar_line_direction(e: &Epipolar, q: DVec2) -> DVec2 {
    q * e.epipole.z - e.epipole.truncate()
}

pub fn perimeter(screen: DVec2) -> f64 {
    2.0 * (screen.x + screen.y)
}

/// Point on the screen border at perimeter position p (clockwise from the
/// top-left corner).
pub fn border_point_from_perimeter(screen: DVec2, p: f64) -> DVec2 {
    let (w, h) = (screen.x, screen.y);
    let p = p.rem_euclid(perimeter(screen));
    if p < w {
        DVec2::new(p, 0.0)
    } else if p < w + h {
        DVec2::new(w, p - w)
    } else if p < 2.0 * w + h {
        DVec2::new(2.0 * w + h - p, h)
    } else {
        DVec2::new(0.0, 2.0 * (w + h) - p)
    }
}

/// Inverse of border_point_from_perimeter for a point on the border.
pub fn perimeter_from_border_point(screen: DVec2, q: DVec2) -> f64 {
    let (w, h) = (screen.x, screen.y);
    // Distances to the four edges; the nearest one holds the point.
    let d = [q.y.abs(), (q.x - w).abs(), (q.y - h).abs(), q.x.abs()];
    let edge = (0..4).min_by(|&a, &b| d[a].total_cmp(&d[b])).unwrap();
    match edge {
        0 => q.x.clamp(0.0, w),
        1 => w + q.y.clamp(0.0, h),
        2 => w + h + (w - q.x).clamp(0.0, w),
        _ => 2.0 * w + h + (h - q.y).clamp(0.0, h),
    }
}

/// Parameters (t_near, t_far) where origin + t dir crosses the screen
/// rectangle; t_near > t_far when it misses.
pub fn screen_ray_interval(screen: DVec2, origin: DVec2, dir: DVec2) -> (f64, f64) {
    let (mut t_near, mut t_far) = (-3.0e38f64, 3.0e38f64);
    for a in 0..2 {
        if dir[a].abs() > 1e-12 {
            let t0 = (0.0 - origin[a]) / dir[a];
            let t1 = (screen[a] - origin[a]) / dir[a];
            t_near = t_near.max(t0.min(t1));
            t_far = t_far.min(t0.max(t1));
        } else if origin[a] < 0.0 || origin[a] > screen[a] {
            // Parallel to this slab and outside it: no crossing.
            t_near = 3.0e38;
            t_far = -3.0e38;
        }
    }
    (t_near, t_far)
}

/// A slice's sampled segment: from `entry` to `exit` (exit possibly moved
/// off screen so that samples stay at least a pixel apart).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliceEnds {
    pub entry: DVec2,
    pub exit: DVec2,
    pub valid: bool,
}

pub fn slice_ends(e: &Epipolar, slice: u32) -> SliceEnds {
    let exit = border_point_from_perimeter(e.screen, (slice as f64 + 0.5) / e.slices as f64 * perimeter(e.screen));
    // Back from the exit towards the epipole: t = 0 at the exit, t = -1 / w
    // at a finite epipole; the slice starts at the epipole or where the line
    // enters the screen, whichever comes later.
    let dir = epipolar_line_direction(e, exit);
    let (t_near, _) = screen_ray_interval(e.screen, exit, dir);
    let t_epipole = if e.epipole.z > EPIPOLE_MIN_W { -1.0 / e.epipole.z } else { f64::MIN };
    let t_entry = t_near.max(t_epipole).min(0.0);
    let entry = exit + dir * t_entry;
    let length = (exit - entry).length();
    // Lines that meet the screen only at their exit point carry no pixel.
    let valid = length >= 1.0;
    let min_length = e.samples_per_slice as f64;
    let exit = if valid && length < min_length { entry + (exit - entry) * (min_length / length) } else { exit };
    SliceEnds { entry, exit, valid }
}

/// Sample distribution along a slice: u (0 at entry, 1 at exit) from the
/// sample coordinate x in [0, 1].
pub fn epipolar_u_from_x(x: f64) -> f64 {
    let a = EPIPOLAR_DENSITY_GAIN;
    x * (1.0 - a + a * x)
}

pub fn epipolar_x_from_u(u: f64) -> f64 {
    let a = EPIPOLAR_DENSITY_GAIN;
    let b = 1.0 - a;
    (-b + (b * b + 4.0 * a * u.max(0.0)).sqrt()) / (2.0 * a)
}

/// Screen position of sample k of a slice.
pub fn sample_screen_position(e: &Epipolar, ends: &SliceEnds, k: u32) -> DVec2 {
    let x = k as f64 / (e.samples_per_slice - 1) as f64;
    ends.entry + (ends.exit - ends.entry) * epipolar_u_from_x(x)
}

/// Fractional slice coordinate of a pixel: slice i's exit point sits at
/// s = i; the pixel lies between slices floor(s) and floor(s) + 1 (mod slices).
pub fn pixel_slice_coordinate(e: &Epipolar, pixel: DVec2) -> f64 {
    let dir = epipolar_line_direction(e, pixel);
    // At the epipole itself (|dir| = distance w) any slice will do.
    if dir.length() < 1e-6 * e.epipole.z {
        return 0.0;
    }
    let (_, t_far) = screen_ray_interval(e.screen, pixel, dir);
    let exit = pixel + dir * t_far;
    perimeter_from_border_point(e.screen, exit) / perimeter(e.screen) * e.slices as f64 - 0.5
}

/// Fractional sample coordinate of a pixel along a slice (0 .. samples - 1),
/// and its distance in pixels from the slice's line.
pub fn pixel_sample_coordinate(e: &Epipolar, ends: &SliceEnds, pixel: DVec2) -> (f64, f64) {
    let d = ends.exit - ends.entry;
    let len2 = d.length_squared().max(1e-12);
    let u = (pixel - ends.entry).dot(d) / len2;
    let off_line = ((pixel - ends.entry) - d * u).length();
    (epipolar_x_from_u(u) * (e.samples_per_slice - 1) as f64, off_line)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{camera_basis, perspective_infinite_reverse};
    use glam::DVec4;

    fn clip_from_camera(yaw: f64, pitch: f64, fov: f64, aspect: f64) -> DMat4 {
        let (r, u, f) = camera_basis(yaw, pitch, 0.0);
        let view = DMat4::from_cols(
            DVec4::new(r.x, u.x, -f.x, 0.0),
            DVec4::new(r.y, u.y, -f.y, 0.0),
            DVec4::new(r.z, u.z, -f.z, 0.0),
            DVec4::W,
        );
        perspective_infinite_reverse(fov.to_radians(), aspect, 0.25) * view
    }

    #[test]
    fn perimeter_round_trips_and_density_pair_inverts() {
        let screen = DVec2::new(320.0, 180.0);
        for i in 0..1000 {
            let p = i as f64 / 1000.0 * perimeter(screen);
            let q = border_point_from_perimeter(screen, p);
            assert!((perimeter_from_border_point(screen, q) - p).abs() < 1e-9, "{p} -> {q}");
        }
        for i in 0..=100 {
            let x = i as f64 / 100.0;
            assert!((epipolar_x_from_u(epipolar_u_from_x(x)) - x).abs() < 1e-12);
        }
        // Denser near the epipole.
        assert!(epipolar_u_from_x(0.01) < 0.01 && epipolar_u_from_x(0.99) < 0.99);
    }

    /// Sun directions that put the epipole at the centre, near a corner, on
    /// the border, off each side, behind the camera, and straight up or down.
    fn cases() -> Vec<(&'static str, DMat4, DVec3)> {
        let aspect = 16.0 / 9.0;
        let cam = clip_from_camera(0.0, 0.0, 60.0, aspect);
        let half_v = 30f64.to_radians();
        let half_h = (half_v.tan() * aspect).atan();
        let dir = |az: f64, el: f64| crate::world::sun_direction(el.to_degrees(), az.to_degrees());
        vec![
            ("centre", cam, dir(0.0, 0.0)),
            ("near a corner", cam, dir(0.95 * half_h, 0.9 * half_v)),
            ("on the top border", cam, dir(0.0, half_v)),
            ("on the right border", cam, dir(half_h, 0.0)),
            ("off the left", cam, dir(-1.4 * half_h, 0.0)),
            ("off the right", cam, dir(1.5 * half_h, 0.1)),
            ("off the top", cam, dir(0.1, 1.6 * half_v)),
            ("off the bottom", cam, dir(-0.2, -1.7 * half_v)),
            ("behind", cam, dir(std::f64::consts::PI + 0.2, -0.1)),
            ("perpendicular", cam, dir(std::f64::consts::FRAC_PI_2, 0.0)),
            ("straight up", cam, DVec3::Z),
            ("straight down", cam, -DVec3::Z),
            ("looking up at the sun", clip_from_camera(0.0, 89.0, 60.0, aspect), DVec3::Z),
        ]
    }

    /// The property the min-max trees rest on: every camera ray of a slice
    /// lies in one plane with the sun, whatever the sun's direction; the
    /// perpendicular cases put the epipole at (or almost at) infinity.
    #[test]
    fn rays_of_a_slice_lie_in_one_plane_with_the_sun() {
        let screen = DVec2::new(320.0, 180.0);
        let mut all = cases();
        let cam = all[0].1;
        for tilt in [1e-9, 1e-6, 1e-3, -1e-6] {
            all.push(("nearly perpendicular", cam, crate::world::sun_direction(15.0, 90.0 + tilt)));
        }
        all.push(("perpendicular, raised", cam, crate::world::sun_direction(15.0, 90.0)));
        all.push(("perpendicular, left", cam, crate::world::sun_direction(40.0, -90.0)));
        for (name, clip, sun) in all {
            let camera_from_clip = clip.inverse();
            let ray = |p: DVec2| {
                let ndc = DVec2::new(p.x / screen.x * 2.0 - 1.0, 1.0 - p.y / screen.y * 2.0);
                let q = camera_from_clip * DVec4::new(ndc.x, ndc.y, 1.0, 1.0);
                (q.truncate() / q.w).normalize()
            };
            let e = Epipolar::new(&clip, sun, screen, 64, 64);
            for i in 0..e.slices {
                let ends = slice_ends(&e, i);
                if !ends.valid {
                    continue;
                }
                let (a, b) = (ray(ends.entry), ray(ends.exit));
                let normal = a.cross(b);
                if normal.length() < 1e-9 {
                    continue;
                }
                let sine = normal.normalize().dot(sun).abs();
                // The slice's plane contains the sun to f64 rounding; the
                // epipole clamped to 100 screen diagonals (and turned by the
                // aspect ratio) that came before left sines up to 0.28 here.
                assert!(sine < 1e-9, "{name}: slice {i} is {sine:e} out of the sun's plane");
            }
        }
    }

    #[test]
    fn slices_cover_every_pixel_and_none_is_degenerate() {
        let screen = DVec2::new(160.0, 90.0);
        for (name, clip, sun) in cases() {
            let e = Epipolar::new(&clip, sun, screen, 128, 64);
            assert!(e.epipole.is_finite(), "{name}");
            let ends: Vec<SliceEnds> = (0..e.slices).map(|i| slice_ends(&e, i)).collect();
            let valid = ends.iter().filter(|s| s.valid).count();
            assert!(valid >= e.slices as usize / 4, "{name}: only {valid} valid slices");
            for s in ends.iter().filter(|s| s.valid) {
                assert!(s.entry.is_finite() && s.exit.is_finite(), "{name}");
                let len = (s.exit - s.entry).length();
                // At least a pixel between samples.
                assert!(len >= (e.samples_per_slice - 1) as f64 - 1e-6, "{name}: slice of {len} px");
                assert!(
                    s.entry.x >= -1e-6
                        && s.entry.x <= screen.x + 1e-6
                        && s.entry.y >= -1e-6
                        && s.entry.y <= screen.y + 1e-6,
                    "{name}: entry {}",
                    s.entry
                );
            }
            for y in 0..90 {
                for x in 0..160 {
                    let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    let s = pixel_slice_coordinate(&e, p);
                    assert!(s.is_finite(), "{name}: pixel {p}");
                    let i0 = (s.floor() as i64).rem_euclid(e.slices as i64) as u32;
                    let i1 = (i0 + 1) % e.slices;
                    // The pixel lies on the segment of at least one neighbouring valid slice's wedge.
                    let covered = [i0, i1].iter().any(|&i| {
                        let ends = &ends[i as usize];
                        if !ends.valid {
                            return false;
                        }
                        let (k, off) = pixel_sample_coordinate(&e, ends, p);
                        k.is_finite()
                            && (-0.5..=e.samples_per_slice as f64 - 0.5).contains(&k)
                            && off < 0.05 * screen.length()
                    });
                    assert!(covered, "{name}: pixel {p} (slice coordinate {s}) is not covered");
                }
            }
        }
    }
}

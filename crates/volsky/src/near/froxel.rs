//! Twin of shaders/common/froxel.wgsl: the froxel grid's depth slices and
//! the light clusters' boxes, in f64.

use super::NearSetup;
use crate::world::FrameSetup;
use glam::{DVec2, DVec3, UVec3};

pub fn froxel_depth(near: &NearSetup, u: f64) -> f64 {
    near.depth_scale * ((1.0 + near.split / near.depth_scale).powf(u) - 1.0)
}

pub fn froxel_depth_coordinate(near: &NearSetup, d: f64) -> f64 {
    (1.0 + d / near.depth_scale).ln() / (1.0 + near.split / near.depth_scale).ln()
}

pub fn froxel_pixel(near: &NearSetup, frame: &FrameSetup, xy: DVec2) -> DVec2 {
    xy / DVec2::new(near.froxels.x as f64, near.froxels.y as f64) * DVec2::new(frame.width as f64, frame.height as f64)
}

/// Twin of WGSL light_halo_radius. units: m
pub fn light_halo_radius(near: &NearSetup, c: DVec3) -> f64 {
    if near.halo_froxels <= 0.0 {
        return 0.0;
    }
    (near.halo_froxels * c.length() * near.froxel_angle).max(crate::constants::HALO_MIN_RADIUS_M)
}

/// Twin of WGSL sphere_touches_column.
pub fn sphere_touches_column(near: &NearSetup, frame: &FrameSetup, t: glam::UVec2, center: DVec3, radius: f64) -> bool {
    let f0 = t * near.cluster_froxels.truncate();
    let f1 = (f0 + near.cluster_froxels.truncate()).min(near.froxels.truncate());
    let ray = |x: u32, y: u32| frame.camera_ray_direction(froxel_pixel(near, frame, DVec2::new(x as f64, y as f64)));
    let mid = frame.camera_ray_direction(froxel_pixel(near, frame, 0.5 * (f0 + f1).as_dvec2()));
    let along = center.dot(mid);
    if along < -radius {
        return false;
    }
    let corners = [ray(f0.x, f0.y), ray(f1.x, f0.y), ray(f1.x, f1.y), ray(f0.x, f1.y)];
    (0..4).all(|k| {
        let n = corners[k].cross(corners[(k + 1) % 4]).normalize();
        let n = if n.dot(mid) < 0.0 { -n } else { n };
        n.dot(center) >= -radius
    })
}

/// Twin of WGSL Aabb. units: m (camera-relative)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub lo: DVec3,
    pub hi: DVec3,
}

pub fn get_cluster_bounds(near: &NearSetup, frame: &FrameSetup, c: UVec3) -> Aabb {
    let f0 = c * near.cluster_froxels;
    let f1 = (f0 + near.cluster_froxels).min(near.froxels);
    let d_a = froxel_depth(near, f0.z as f64 / near.froxels.z as f64);
    let d_b = froxel_depth(near, f1.z as f64 / near.froxels.z as f64);
    let mid = 0.5 * DVec2::new((f0.x + f1.x) as f64, (f0.y + f1.y) as f64);
    let center = frame.camera_ray_direction(froxel_pixel(near, frame, mid));
    let corners: Vec<DVec3> = (0..4)
        .map(|k| {
            let xy =
                DVec2::new(if k & 1 != 0 { f1.x } else { f0.x } as f64, if k & 2 != 0 { f1.y } else { f0.y } as f64);
            frame.camera_ray_direction(froxel_pixel(near, frame, xy))
        })
        .collect();
    let cos_min = corners.iter().map(|v| v.dot(center)).fold(1.0, f64::min);
    let mut b = Aabb { lo: DVec3::splat(f64::INFINITY), hi: DVec3::splat(f64::NEG_INFINITY) };
    for v in &corners {
        let along = v.dot(center);
        for z in [d_a * cos_min, d_b] {
            let p = *v * (z / along);
            b.lo = b.lo.min(p);
            b.hi = b.hi.max(p);
        }
    }
    b
}

/// The distance from the sphere's centre to the box less its radius:
/// negative or 0 where sphere_touches_box. units: m
pub fn sphere_box_gap(center: DVec3, radius: f64, b: &Aabb) -> f64 {
    (center.clamp(b.lo, b.hi) - center).length() - radius
}

pub fn sphere_touches_box(center: DVec3, radius: f64, b: &Aabb) -> bool {
    let d = center.clamp(b.lo, b.hi) - center;
    d.length_squared() <= radius * radius
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (NearSetup, FrameSetup) {
        let mut scene = crate::Scene::default_scene();
        scene.output.width = 320;
        scene.output.height = 180;
        let hf = crate::world::Heightfield::generate(&scene.terrain, scene.atmosphere.bottom_radius_m);
        let frame = FrameSetup::new(&scene, &hf);
        (NearSetup::new(&scene, &frame, 4), frame)
    }

    #[test]
    fn depth_slices_grow_from_the_camera_to_the_split() {
        let (near, _) = setup();
        assert_eq!(froxel_depth(&near, 0.0), 0.0);
        assert!((froxel_depth(&near, 1.0) - near.split).abs() < 1e-9);
        let thickness = |k: u32| {
            let n = near.froxels.z as f64;
            froxel_depth(&near, (k + 1) as f64 / n) - froxel_depth(&near, k as f64 / n)
        };
        assert!(thickness(0) < 1.0 && thickness(near.froxels.z - 1) > 50.0);
        for d in [0.5, 10.0, 300.0, 1499.0] {
            assert!((froxel_depth(&near, froxel_depth_coordinate(&near, d)) - d).abs() < 1e-9 * d.max(1.0));
        }
    }

    #[test]
    fn a_clusters_box_holds_every_ray_of_its_froxels() {
        let (near, frame) = setup();
        let n = near.froxels;
        for c in [UVec3::new(0, 0, 0), UVec3::new(1, 1, 3), near.clusters - UVec3::ONE] {
            let b = get_cluster_bounds(&near, &frame, c);
            let f0 = c * near.cluster_froxels;
            let f1 = (f0 + near.cluster_froxels).min(n);
            let mut rng = crate::rng::SplitMix64(c.x as u64 * 7 + c.z as u64);
            for _ in 0..2000 {
                let xy = DVec2::new(rng.uniform(f0.x as f64, f1.x as f64), rng.uniform(f0.y as f64, f1.y as f64));
                let u = rng.uniform(f0.z as f64, f1.z as f64) / n.z as f64;
                let p = frame.camera_ray_direction(froxel_pixel(&near, &frame, xy)) * froxel_depth(&near, u);
                let inside = p.cmpge(b.lo - DVec3::splat(1e-6)).all() && p.cmple(b.hi + DVec3::splat(1e-6)).all();
                assert!(inside, "cluster {c}: {p} outside {b:?}");
            }
        }
    }
}

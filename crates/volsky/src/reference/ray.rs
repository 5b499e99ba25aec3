//! Twins of shaders/common/ray.wgsl.

use super::atmosphere::*;
use crate::params::Atmosphere;
use glam::DVec3;

#[derive(Debug, Clone, Copy)]
pub struct RaySegment {
    pub t_start: f64,
    pub t_end: f64,
    pub hits_ground: bool,
    pub r: f64,
    pub mu: f64,
}

pub fn get_ray_segment(atm: &Atmosphere, planet_center: DVec3, origin: DVec3, dir: DVec3) -> RaySegment {
    let to_origin = origin - planet_center;
    let r = to_origin.length();
    let mu = to_origin.dot(dir) / r;
    let top = atm.top_radius_m;
    let mut seg = RaySegment { t_start: 0.0, t_end: 0.0, hits_ground: ray_intersects_ground(atm, r, mu), r, mu };
    if r > top {
        let discriminant = (top - r) * (top + r) + r * r * mu * mu;
        if mu >= 0.0 || discriminant < 0.0 {
            seg.hits_ground = false;
            return seg;
        }
        seg.t_start = -r * mu - discriminant.sqrt();
    }
    seg.t_end = if seg.hits_ground {
        distance_to_bottom_atmosphere_boundary(atm, r, mu)
    } else {
        distance_to_top_atmosphere_boundary(atm, r, mu)
    };
    seg
}

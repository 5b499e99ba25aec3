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

/// Twin of WGSL get_far_ray_transmittance: the transmittance of start ..
/// end (metres) along the camera ray `dir` from the table, with the planet
/// centre camera-relative.
pub fn get_far_ray_transmittance(
    atm: &Atmosphere,
    lut: &OpticalDepthTable,
    planet_center: DVec3,
    dir: DVec3,
    start: f64,
    end: f64,
) -> DVec3 {
    let p0 = dir * start - planet_center;
    let r0 = p0.length();
    let mu0 = p0.dot(dir) / r0;
    get_transmittance_along_ray(atm, lut, r0, mu0, (end - start).max(0.0), ray_intersects_ground(atm, r0, mu0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The far level's stretch of a ray has the transmittance that direct
    /// integration gives from its start to its end, through the camera's
    /// geometry (the table's own error is tested with the table).
    #[test]
    fn far_ray_transmittance_is_the_stretch_between_its_ends() {
        let atm = Atmosphere::default();
        let table = OpticalDepthTable::build(&atm);
        let planet_center = DVec3::new(0.0, 0.0, -atm.bottom_radius_m - 2_000.0);
        for dir in [DVec3::new(0.0, 1.0, 0.05), DVec3::new(0.3, 1.0, -0.1), DVec3::new(0.0, 0.2, 1.0)] {
            let dir = dir.normalize();
            let seg = get_ray_segment(&atm, planet_center, DVec3::ZERO, dir);
            let (start, end) = (0.25 * seg.t_end, 0.75 * seg.t_end);
            let t = get_far_ray_transmittance(&atm, &table, planet_center, dir, start, end);
            let n = 4000;
            let mut depth = DVec3::ZERO;
            for i in 0..n {
                let p = dir * (start + (i as f64 + 0.5) / n as f64 * (end - start)) - planet_center;
                let d = get_layer_densities(&atm, p.length() - atm.bottom_radius_m);
                depth += get_extinction(&atm, d) * (end - start) / n as f64;
            }
            let exact = DVec3::new((-depth.x).exp(), (-depth.y).exp(), (-depth.z).exp());
            assert!(((t - exact) / exact).abs().max_element() < 1e-2, "{dir}: {t} vs {exact}");
        }
    }
}

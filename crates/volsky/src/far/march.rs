//! Twin of shaders/common/far_march.wgsl: the far level's growing-step march.

pub use crate::constants::{FAR_MIN_TRANSMITTANCE, FAR_MS_STRIDE};
use crate::params::Atmosphere;
use crate::reference::atmosphere::{
    get_extinction, get_layer_densities, mie_phase_function, rayleigh_phase_function, SunTransmittance,
};
use crate::reference::multiple_scattering::MultipleScatteringPerUnit;
use crate::reference::single_scattering::{segment_integral, sun_in_scattering, Scattering};
use glam::DVec3;

/// Distance from the start of step i's beginning: Algorithm 1's level L2,
/// step_i = span 2 (i + 1) / (T2 (T2 + 1)), summed.
pub fn far_step_boundary(i: u32, steps: u32, span: f64) -> f64 {
    span * (i as f64 * (i + 1) as f64) / (steps as f64 * (steps + 1) as f64)
}

/// `light_visibility(p0, p1)` is the lit fraction of the step from p0 to p1:
/// on the GPU the walk of a slice's tree (`minmax::tree_lit_fraction`), the
/// sample's own slice or, for a fallback pixel, the nearer of the two
/// around it.
#[allow(clippy::too_many_arguments)]
pub fn integrate_far(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    planet_center: DVec3,
    sun_direction: DVec3,
    dir: DVec3,
    t_start: f64,
    t_end: f64,
    steps: u32,
    light_visibility: &dyn Fn(DVec3, DVec3) -> f64,
) -> Scattering {
    let mut result = Scattering { inscatter: DVec3::ZERO, transmittance: DVec3::ONE };
    if t_end <= t_start {
        return result;
    }
    let nu = dir.dot(sun_direction);
    let (phase_r, phase_m) = (rayleigh_phase_function(nu), mie_phase_function(atm.mie_g, nu));
    let span = t_end - t_start;
    // The multiple-scattering table at each FAR_MS_STRIDE steps' ends and
    // middle, interpolated along the ray by the parabola through the three;
    // the densities each step's own.
    let ms_at = |t: f64| MultipleScatteringPerUnit::at(atm, lut, dir * t - planet_center, sun_direction, dir);
    let (mut ms_tb, mut ms_b) = (t_start, ms_at(t_start));
    for stride in (0..steps).step_by(FAR_MS_STRIDE as usize) {
        let stride_end = (stride + FAR_MS_STRIDE).min(steps);
        let (ms_ta, ms_a) = (ms_tb, ms_b);
        ms_tb = t_start + far_step_boundary(stride_end, steps, span);
        let ms_m = ms_at(0.5 * (ms_ta + ms_tb));
        ms_b = ms_at(ms_tb);
        for i in stride..stride_end {
            let t0 = t_start + far_step_boundary(i, steps, span);
            let t1 = t_start + far_step_boundary(i + 1, steps, span);
            let dt = t1 - t0;
            let p = dir * (0.5 * (t0 + t1));
            let to_p = p - planet_center;
            let densities = get_layer_densities(atm, to_p.length() - atm.bottom_radius_m);
            let sigma_t = get_extinction(atm, densities);
            let visibility = light_visibility(dir * t0, dir * t1);
            let w = (0.5 * (t0 + t1) - ms_ta) / (ms_tb - ms_ta).max(1e-3);
            let mut j = MultipleScatteringPerUnit::quadratic([ms_a, ms_m, ms_b], w).source(atm, densities);
            if visibility > 0.0 {
                j += sun_in_scattering(atm, lut, to_p, densities, sun_direction, phase_r, phase_m) * visibility;
            }
            result.inscatter += result.transmittance * j * segment_integral(sigma_t, dt);
            let x = -sigma_t * dt;
            result.transmittance *= DVec3::new(x.x.exp(), x.y.exp(), x.z.exp());
            if result.transmittance.max_element() < FAR_MIN_TRANSMITTANCE {
                return result;
            }
        }
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::atmosphere::OpticalDepthTable;
    use crate::reference::single_scattering::integrate_single_scattering;

    #[test]
    fn growing_steps_grow_linearly_and_sum_to_the_span() {
        let (steps, span) = (64, 12_345.0);
        assert_eq!(far_step_boundary(0, steps, span), 0.0);
        assert!((far_step_boundary(steps, steps, span) - span).abs() < 1e-9);
        let step = |i| far_step_boundary(i + 1, steps, span) - far_step_boundary(i, steps, span);
        for i in 0..steps {
            let expected = span * 2.0 * (i + 1) as f64 / (steps as f64 * (steps + 1) as f64);
            assert!((step(i) - expected).abs() < 1e-9);
        }
    }

    /// The multiple-scattering table read at each FAR_MS_STRIDE steps' ends
    /// and middle gives the march's in-scattering that reading it at every
    /// step's midpoint gives (the march before the stride), on rays
    /// down from 12 km, along the ground and up, at a low and a high sun.
    #[test]
    fn the_strided_multiple_scattering_matches_a_read_at_every_step() {
        use crate::reference::multiple_scattering::{multiple_scattering_in_scattering, AtmosphereTables};
        let atm = Atmosphere::default();
        let tables = AtmosphereTables::build(&atm);
        let steps = 96;
        let every_step = |planet_center: DVec3, sun: DVec3, dir: DVec3, t_end: f64| {
            let mut t = DVec3::ONE;
            let nu = dir.dot(sun);
            let (pr, pm) = (rayleigh_phase_function(nu), mie_phase_function(atm.mie_g, nu));
            let (mut l_ms, mut l_sun) = (DVec3::ZERO, DVec3::ZERO);
            for i in 0..steps {
                let t0 = far_step_boundary(i, steps, t_end);
                let t1 = far_step_boundary(i + 1, steps, t_end);
                let to_p = dir * (0.5 * (t0 + t1)) - planet_center;
                let densities = get_layer_densities(&atm, to_p.length() - atm.bottom_radius_m);
                let sigma_t = get_extinction(&atm, densities);
                let ms = multiple_scattering_in_scattering(&atm, &tables, to_p, densities, sun, dir);
                let sun_j = sun_in_scattering(&atm, &tables, to_p, densities, sun, pr, pm);
                l_ms += t * ms * segment_integral(sigma_t, t1 - t0);
                l_sun += t * sun_j * segment_integral(sigma_t, t1 - t0);
                let x = -sigma_t * (t1 - t0);
                t *= DVec3::new(x.x.exp(), x.y.exp(), x.z.exp());
            }
            (l_ms + l_sun, l_ms / (l_ms + l_sun))
        };
        let mut worst = 0.0f64;
        for sun_elevation_deg in [3.0f64, 60.0] {
            let e = sun_elevation_deg.to_radians();
            let sun = DVec3::new(0.3 * e.cos(), 0.954 * e.cos(), e.sin()).normalize();
            for (height_m, dir, length_m) in [
                (12_000.0, DVec3::new(0.0, 0.9, -0.42), 28_000.0),
                (1_500.0, DVec3::new(0.6, 0.8, -0.01), 120_000.0),
                (300.0, DVec3::new(-0.5, 0.5, 0.7), 60_000.0),
            ] {
                let planet_center = DVec3::new(0.0, 0.0, -atm.bottom_radius_m - height_m);
                let dir = dir.normalize();
                let lit = |_: DVec3, _: DVec3| 1.0;
                let strided = integrate_far(&atm, &tables, planet_center, sun, dir, 0.0, length_m, steps, &lit);
                let (exact, ms_share) = every_step(planet_center, sun, dir, length_m);
                // Not vacuous: multiple scattering is a visible part of
                // every one of these rays.
                assert!(ms_share.min_element() > 0.02, "{ms_share:?}");
                let rel = ((strided.inscatter - exact) / exact).abs().max_element();
                worst = worst.max(rel);
            }
        }
        // Measured 1.4e-5 (1.1e-4 with a stride of 16, 3.6e-3 with 48).
        // Linear interpolation between the stride's ends measured 3.5e-4,
        // and that was visible: a bias over the whole image that took the
        // 1080p sun-behind view's mean FLIP from 0.00079 to 0.00127. The
        // bound is below both.
        assert!(worst < 5e-5, "worst relative difference {worst}");
    }

    /// With enough steps, the growing-step march converges to the same
    /// integral as the equal-step one.
    #[test]
    fn converges_to_the_equal_step_integral() {
        let atm = Atmosphere::default();
        let table = OpticalDepthTable::build(&atm);
        let planet_center = DVec3::new(0.0, 0.0, -atm.bottom_radius_m - 1_500.0);
        let sun = DVec3::new(0.0, 0.99, 0.14).normalize();
        let dir = DVec3::new(0.1, 0.995, 0.02).normalize();
        let lit = |p: DVec3| if (p.y / 3_000.0).sin() > 0.0 { 1.0 } else { 0.0 };
        let lit_step = |a: DVec3, b: DVec3| lit((a + b) * 0.5);
        let a = integrate_far(&atm, &table, planet_center, sun, dir, 0.0, 60_000.0, 4096, &lit_step);
        let b =
            integrate_single_scattering(&atm, &table, planet_center, sun, DVec3::ZERO, dir, 0.0, 60_000.0, 8192, &lit);
        let rel = ((a.inscatter - b.inscatter) / b.inscatter).abs().max_element();
        assert!(rel < 2e-3, "{a:?} vs {b:?}");
        assert!(((a.transmittance - b.transmittance) / b.transmittance).abs().max_element() < 1e-6);
    }
}

//! Twin of shaders/common/far_march.wgsl: the far level's growing-step march.

pub use crate::constants::FAR_MIN_TRANSMITTANCE;
use crate::params::Atmosphere;
use crate::reference::atmosphere::{
    get_extinction, get_layer_densities, mie_phase_function, rayleigh_phase_function, SunTransmittance,
};
use crate::reference::multiple_scattering::multiple_scattering_in_scattering;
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
    for i in 0..steps {
        let t0 = t_start + far_step_boundary(i, steps, span);
        let t1 = t_start + far_step_boundary(i + 1, steps, span);
        let dt = t1 - t0;
        let p = dir * (0.5 * (t0 + t1));
        let to_p = p - planet_center;
        let densities = get_layer_densities(atm, to_p.length() - atm.bottom_radius_m);
        let sigma_t = get_extinction(atm, densities);
        let visibility = light_visibility(dir * t0, dir * t1);
        let mut j = multiple_scattering_in_scattering(atm, lut, to_p, densities, sun_direction, dir);
        if visibility > 0.0 {
            j += sun_in_scattering(atm, lut, to_p, densities, sun_direction, phase_r, phase_m) * visibility;
        }
        result.inscatter += result.transmittance * j * segment_integral(sigma_t, dt);
        let x = -sigma_t * dt;
        result.transmittance *= DVec3::new(x.x.exp(), x.y.exp(), x.z.exp());
        if result.transmittance.max_element() < FAR_MIN_TRANSMITTANCE {
            break;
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

//! Twin of shaders/common/single_scattering.wgsl.

use super::atmosphere::*;
use crate::params::Atmosphere;
use glam::DVec3;

#[derive(Debug, Clone, Copy)]
pub struct Scattering {
    pub inscatter: DVec3,
    pub transmittance: DVec3,
}

pub fn segment_integral(sigma_t: DVec3, dt: f64) -> DVec3 {
    let f = |s: f64| {
        let x = s * dt;
        if x < 1e-3 {
            dt * (1.0 - 0.5 * x)
        } else {
            (1.0 - (-x).exp()) / s
        }
    };
    DVec3::new(f(sigma_t.x), f(sigma_t.y), f(sigma_t.z))
}

/// Twin of WGSL split_blend (common::scattering): the far level's share of
/// the medium at distance t in the split's blend zone [start, end], 0 at
/// its start rising smoothly to 1 at the split; the near level's is 1
/// minus it. A hard split without a zone.
pub fn split_blend(start: f64, end: f64, t: f64) -> f64 {
    if end <= start {
        return if t >= end { 1.0 } else { 0.0 };
    }
    let x = ((t - start) / (end - start)).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Twin of WGSL sun_in_scattering: E_sun T_sun (sigma_s_R P_R + sigma_s_M P_M).
pub fn sun_in_scattering(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    to_p: DVec3,
    densities: DVec3,
    sun_direction: DVec3,
    phase_r: f64,
    phase_m: f64,
) -> DVec3 {
    let r = to_p.length();
    let mu_s = to_p.dot(sun_direction) / r;
    rgb(atm.solar_irradiance)
        * lut.get_transmittance_to_sun(atm, r, mu_s)
        * (rgb(atm.rayleigh_scattering) * densities.x * phase_r + rgb(atm.mie_scattering) * densities.y * phase_m)
}

/// Twin of WGSL carry_scattering.
pub fn carry_scattering(s: Scattering, ratio: f64) -> Scattering {
    let t = s.transmittance.max(DVec3::splat(1e-6));
    let transmittance = DVec3::new(t.x.powf(ratio), t.y.powf(ratio), t.z.powf(ratio));
    let opacity = DVec3::ONE - s.transmittance;
    let scale = |l: f64, o: f64, t: f64| if o > 1e-4 { l * (1.0 - t) / o } else { l };
    let inscatter = DVec3::new(
        scale(s.inscatter.x, opacity.x, transmittance.x),
        scale(s.inscatter.y, opacity.y, transmittance.y),
        scale(s.inscatter.z, opacity.z, transmittance.z),
    );
    Scattering { inscatter, transmittance }
}

/// Twin of WGSL carry_by_source (common::scattering): a neighbour's
/// in-scattering l carried to a ray dd metres longer (shorter for dd < 0),
/// the stretch between the two ends a homogeneous segment of source j per
/// metre and extinction sigma_t seen through the transmittance of its
/// nearer end (t_from the neighbour's, t_to the ray's own); at least 0.
pub fn carry_by_source(l: DVec3, t_from: DVec3, t_to: DVec3, j: DVec3, sigma_t: DVec3, dd: f64) -> DVec3 {
    let t_near = if dd > 0.0 { t_from } else { t_to };
    (l + dd.signum() * j * t_near * segment_integral(sigma_t, dd.abs())).max(DVec3::ZERO)
}

/// Twin of WGSL CarrySource: (L / (1 - T), log2 T) of a ray.
#[derive(Debug, Clone, Copy)]
pub struct CarrySource {
    pub per_opacity: DVec3,
    pub log2_transmittance: DVec3,
}

/// Twin of WGSL carry_source.
pub fn carry_source(s: Scattering) -> CarrySource {
    let t = s.transmittance.max(DVec3::splat(1e-6));
    CarrySource {
        per_opacity: s.inscatter / (DVec3::ONE - s.transmittance).max(DVec3::splat(1e-30)),
        log2_transmittance: DVec3::new(t.x.log2(), t.y.log2(), t.z.log2()),
    }
}

/// Twin of WGSL carried_inscatter: carry_scattering's L from a CarrySource.
pub fn carried_inscatter(c: CarrySource, ratio: f64) -> DVec3 {
    let l = c.log2_transmittance * ratio;
    c.per_opacity * (DVec3::ONE - DVec3::new(l.x.exp2(), l.y.exp2(), l.z.exp2()))
}

/// `lut` supplies sun transmittance (table twin or exact integration);
/// `light_visibility` is the entry file's visibility function.
pub fn integrate_single_scattering(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    planet_center: DVec3,
    sun_direction: DVec3,
    origin: DVec3,
    dir: DVec3,
    t_start: f64,
    t_end: f64,
    steps: u32,
    light_visibility: &dyn Fn(DVec3) -> f64,
) -> Scattering {
    let mut result = Scattering { inscatter: DVec3::ZERO, transmittance: DVec3::ONE };
    if t_end <= t_start {
        return result;
    }
    let nu = dir.dot(sun_direction);
    let phase_r = rayleigh_phase_function(nu);
    let phase_m = mie_phase_function(atm.mie_g, nu);
    let dt = (t_end - t_start) / steps as f64;
    for i in 0..steps {
        let t = t_start + (i as f64 + 0.5) * dt;
        let p = origin + dir * t;
        let to_p = p - planet_center;
        let densities = get_layer_densities(atm, to_p.length() - atm.bottom_radius_m);
        let sigma_t = get_extinction(atm, densities);
        let j = sun_in_scattering(atm, lut, to_p, densities, sun_direction, phase_r, phase_m) * light_visibility(p)
            + super::multiple_scattering::multiple_scattering_in_scattering(
                atm,
                lut,
                to_p,
                densities,
                sun_direction,
                dir,
            );
        result.inscatter += result.transmittance * j * segment_integral(sigma_t, dt);
        let seg_t = -sigma_t * dt;
        result.transmittance *= DVec3::new(seg_t.x.exp(), seg_t.y.exp(), seg_t.z.exp());
    }
    result
}

/// The sky from the camera (the origin, `planet_center` relative to it)
/// along dir, unshadowed: integrate_single_scattering over the ray's
/// stretch inside the atmosphere (get_ray_segment).
pub fn integrate_sky_ray(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    planet_center: DVec3,
    sun_direction: DVec3,
    dir: DVec3,
    steps: u32,
) -> Scattering {
    let seg = super::ray::get_ray_segment(atm, planet_center, DVec3::ZERO, dir);
    integrate_single_scattering(
        atm,
        lut,
        planet_center,
        sun_direction,
        DVec3::ZERO,
        dir,
        seg.t_start,
        seg.t_end,
        steps,
        &|_| 1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_blend_rises_smoothly_from_0_to_1_over_the_zone() {
        let (a, b) = (1200.0, 1500.0);
        assert_eq!(split_blend(a, b, 0.0), 0.0);
        assert_eq!(split_blend(a, b, a), 0.0);
        assert_eq!(split_blend(a, b, b), 1.0);
        assert_eq!(split_blend(a, b, 9000.0), 1.0);
        let mut last = 0.0;
        for i in 0..=300 {
            let t = a + i as f64;
            let w = split_blend(a, b, t);
            assert!(w >= last, "falls at {t}");
            // Symmetric about the zone's middle: the two levels' shares
            // mirror each other.
            assert!((w + split_blend(a, b, a + b - t) - 1.0).abs() < 1e-12);
            last = w;
        }
        // Flat at both ends (no kink where the zone starts and ends).
        assert!(split_blend(a, b, a + 1.0) < 1e-4 && split_blend(a, b, b - 1.0) > 1.0 - 1e-4);
        // A hard split.
        assert_eq!((split_blend(b, b, b - 1e-3), split_blend(b, b, b)), (0.0, 1.0));
    }

    /// Plane-parallel limit: with a huge planet and Rayleigh only, a zenith
    /// view from the ground sees
    /// L = E0 P_R(nu) mu0 / (mu0 - mu) (exp(-tau/mu0) - exp(-tau/mu)), mu = 1.
    #[test]
    fn plane_parallel_rayleigh_zenith_view() {
        let mut atm = Atmosphere {
            bottom_radius_m: 6.36e9,
            mie_scattering: [0.0; 3],
            mie_extinction: [0.0; 3],
            ozone_absorption: [0.0; 3],
            ..Atmosphere::default()
        };
        atm.top_radius_m = atm.bottom_radius_m + 60_000.0;
        let planet_center = DVec3::new(0.0, 0.0, -atm.bottom_radius_m);
        let exact = ExactTransmittance { steps: 2000 };
        for sun_zenith_deg in [0.0f64, 30.0, 60.0, 75.0] {
            let mu0 = sun_zenith_deg.to_radians().cos();
            let sun = DVec3::new(0.0, sun_zenith_deg.to_radians().sin(), mu0);
            let dir = DVec3::Z;
            let thickness = atm.top_radius_m - atm.bottom_radius_m;
            let s = integrate_single_scattering(
                &atm,
                &exact,
                planet_center,
                sun,
                DVec3::ZERO,
                dir,
                0.0,
                thickness,
                2000,
                &|_| 1.0,
            );
            let nu = dir.dot(sun);
            let column = atm.rayleigh_scale_height_m * (1.0 - (-thickness / atm.rayleigh_scale_height_m).exp());
            for c in 0..3 {
                let tau = atm.rayleigh_scattering[c] * column;
                let e0 = atm.solar_irradiance[c];
                let expected = if (mu0 - 1.0).abs() < 1e-12 {
                    // Limit mu0 -> mu: E0 P tau exp(-tau).
                    e0 * rayleigh_phase_function(nu) * tau * (-tau).exp()
                } else {
                    e0 * rayleigh_phase_function(nu) * mu0 / (mu0 - 1.0) * ((-tau / mu0).exp() - (-tau).exp())
                };
                let rel = (s.inscatter[c] - expected).abs() / expected;
                assert!(
                    rel < 5e-3,
                    "sun zenith {sun_zenith_deg}, channel {c}: {} vs {expected} ({rel})",
                    s.inscatter[c]
                );
            }
        }
    }

    /// A homogeneous, non-absorbing medium lit with T_sun = 1: L = J (1 - exp(-sigma_t d)) / sigma_t.
    /// Carrying a homogeneous ray's result to another length gives that
    /// length's exact result.
    #[test]
    fn carry_scattering_is_exact_for_homogeneous_media() {
        let sigma = DVec3::new(1e-4, 2e-4, 4e-4);
        let j = DVec3::new(3e-6, 2e-6, 1e-6);
        let exact = |d: f64| Scattering {
            inscatter: j * (DVec3::ONE - (-sigma * d).exp()) / sigma,
            transmittance: (-sigma * d).exp(),
        };
        let carried = carry_scattering(exact(3_000.0), 5_000.0 / 3_000.0);
        assert!((carried.inscatter - exact(5_000.0).inscatter).abs().max_element() < 1e-12);
        assert!((carried.transmittance - exact(5_000.0).transmittance).abs().max_element() < 1e-12);
    }

    /// Along a homogeneous ray of one source the carry by source is exact,
    /// lengthening or shortening.
    #[test]
    fn carry_by_source_is_exact_for_a_homogeneous_ray() {
        let sigma = DVec3::new(1e-4, 2e-4, 4e-4);
        let j = DVec3::new(3e-6, 2e-6, 1e-6);
        let l = |d: f64| j * (DVec3::ONE - (-sigma * d).exp()) / sigma;
        let t = |d: f64| (-sigma * d).exp();
        for (from, to) in [(3_000.0, 5_000.0), (5_000.0, 3_000.0), (100.0, 20_000.0)] {
            let carried = carry_by_source(l(from), t(from), t(to), j, sigma, to - from);
            assert!(((carried - l(to)) / l(to)).abs().max_element() < 1e-12, "{from} -> {to}: {carried} vs {}", l(to));
        }
    }

    /// A ray that descends into denser air whose source changes on the
    /// way (as towards the ground seen from altitude): carried to a
    /// neighbour that ends 10 % farther or nearer, the carry by the source
    /// at that neighbour's end is closer to the exact integral than the
    /// homogeneous carry by the ratio of lengths.
    #[test]
    fn carry_by_source_follows_a_source_that_changes_along_the_ray() {
        // Extinction rising e-fold every 4 km along the ray, the source per
        // unit extinction falling by half over 40 km.
        let sigma = |s: f64| DVec3::new(1e-5, 2e-5, 4e-5) * (s / 4_000.0).exp();
        let per_extinction = |s: f64| DVec3::new(2.0, 1.0, 0.5) * (1.0 - s / 40_000.0);
        // (L, T) at distance d, by fine midpoint steps.
        let exact = |d: f64| {
            let (mut l, mut depth, n) = (DVec3::ZERO, DVec3::ZERO, 20_000);
            for i in 0..n {
                let s = (i as f64 + 0.5) * d / n as f64;
                let k = sigma(s) * (d / n as f64);
                l += per_extinction(s) * (-depth).exp() * (DVec3::ONE - (-k).exp());
                depth += k;
            }
            (l, (-depth).exp())
        };
        let (l, t) = exact(20_000.0);
        for d in [18_000.0, 22_000.0] {
            let (want, t_to) = exact(d);
            let err = |got: DVec3| ((got - want) / want).abs().max_element();
            let homogeneous = carry_scattering(Scattering { inscatter: l, transmittance: t }, d / 20_000.0).inscatter;
            let by_source = carry_by_source(l, t, t_to, per_extinction(d) * sigma(d), sigma(d), d - 20_000.0);
            // Measured: 0.00086 against 0.0171 at 18 km, 0.00011 against
            // 0.00059 at 22 km; the bound takes half.
            assert!(err(by_source) < 0.5 * err(homogeneous), "d {d}: {} vs {}", err(by_source), err(homogeneous));
        }
    }

    /// The prepared carry gives carry_scattering's in-scattering wherever the
    /// ray is not nearly transparent, and L times the ratio where it is.
    #[test]
    fn prepared_carry_equals_carry_scattering() {
        let l = DVec3::new(3e-3, 2e-3, 1e-3);
        for t in [0.9, 0.5, 0.02, 1e-7] {
            for ratio in [0.8, 1.0, 1.21] {
                let s = Scattering { inscatter: l, transmittance: DVec3::new(t, t * 0.9, t * 0.7) };
                let a = carried_inscatter(carry_source(s), ratio);
                let b = carry_scattering(s, ratio).inscatter;
                assert!(((a - b) / b).abs().max_element() < 1e-12, "T {t}, ratio {ratio}: {a} vs {b}");
            }
        }
        let thin = Scattering { inscatter: l, transmittance: DVec3::splat(1.0 - 1e-6) };
        let a = carried_inscatter(carry_source(thin), 1.5);
        assert!(((a - l * 1.5) / (l * 1.5)).abs().max_element() < 1e-5, "{a}");
    }

    #[test]
    fn homogeneous_segment_closed_form() {
        let sigma = DVec3::new(1e-4, 2e-4, 4e-4);
        let d = 5_000.0;
        let exact = (DVec3::ONE - (-sigma * d).exp()) / sigma;
        let mut numeric = DVec3::ZERO;
        let mut t = DVec3::ONE;
        let steps = 7;
        for _ in 0..steps {
            numeric += t * segment_integral(sigma, d / steps as f64);
            t *= (-sigma * d / steps as f64).exp();
        }
        assert!((numeric - exact).abs().max_element() < 1e-9 * d);
    }
}

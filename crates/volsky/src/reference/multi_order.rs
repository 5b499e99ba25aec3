//! A converged multi-order reference for sky radiance: Monte Carlo path
//! tracing in f64 through the same spherical atmosphere, order by order,
//! with no approximation beyond the model itself. Free paths are sampled by
//! delta tracking against the extinction at the ground (an upper bound at
//! every altitude), each scattering event picks Rayleigh or Mie in
//! proportion to their coefficients and samples that phase function
//! exactly (Rayleigh by rejection, Cornette-Shanks through
//! Henyey-Greenstein with the bounded ratio as a weight), absorption weights
//! the path by sigma_s / sigma_t, and every event, the ground's Lambertian
//! bounce included, connects to the sun (its transmittance and the
//! planet's shadow from the optical depth table). The estimate of order n
//! is the sunlight that reaches the camera after exactly n events. It is
//! slow (a few hundred thousand paths per direction and channel) and meant
//! for a few directions in tests, as the yardstick of the
//! multiple-scattering table (Hillaire 2020), which it shares nothing with.

use super::atmosphere::*;
use super::math::PI;
use crate::params::Atmosphere;
use crate::rng::SplitMix64 as Rng;
use glam::DVec3;
use rayon::prelude::*;

/// A unit vector perpendicular to `n`, and a third one: a frame around n.
fn frame_around(n: DVec3) -> (DVec3, DVec3) {
    let a = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let t = n.cross(a).normalize();
    (t, n.cross(t))
}

fn rotate(n: DVec3, cos_theta: f64, phi: f64) -> DVec3 {
    let (t, b) = frame_around(n);
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    n * cos_theta + sin_theta * (phi.cos() * t + phi.sin() * b)
}

/// Rayleigh's (1 + mu^2): rejection against its maximum 2.
fn sample_rayleigh_cosine(rng: &mut Rng) -> f64 {
    loop {
        let mu = 2.0 * rng.next_f64() - 1.0;
        if 2.0 * rng.next_f64() <= 1.0 + mu * mu {
            return mu;
        }
    }
}

/// Henyey-Greenstein's cosine for asymmetry g (its inverse CDF).
fn sample_henyey_greenstein_cosine(g: f64, rng: &mut Rng) -> f64 {
    let u = rng.next_f64();
    if g.abs() < 1e-4 {
        return 2.0 * u - 1.0;
    }
    let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
}

/// The medium at a point of one channel: (sigma_t, sigma_s_R, sigma_s_M).
fn medium(atm: &Atmosphere, p: DVec3, channel: usize) -> (f64, f64, f64) {
    let d = get_layer_densities(atm, p.length() - atm.bottom_radius_m);
    let s_r = atm.rayleigh_scattering[channel] * d.x;
    let s_m = atm.mie_scattering[channel] * d.y;
    let t = s_r + atm.mie_extinction[channel] * d.y + atm.ozone_absorption[channel] * d.z;
    (t, s_r, s_m)
}

/// Where a ray from p (planet-centred) along dir leaves the atmosphere or
/// meets the ground: (distance, meets the ground).
fn exit(atm: &Atmosphere, p: DVec3, dir: DVec3) -> (f64, bool) {
    let r = p.length();
    let mu = p.dot(dir) / r;
    if ray_intersects_ground(atm, r, mu) {
        (distance_to_bottom_atmosphere_boundary(atm, r, mu), true)
    } else {
        (distance_to_top_atmosphere_boundary(atm, r, mu), false)
    }
}

/// Sky radiance (W m^-2 sr^-1 nm^-1) per scattering order 1 ..= max_order
/// towards a camera at `altitude_m` looking along `view` (z up at the
/// camera), with the sun towards `sun`: `paths` paths per channel, split
/// into seeded batches so the result does not depend on the thread count.
pub fn sky_radiance_by_order(
    atm: &Atmosphere,
    lut: &OpticalDepthTable,
    altitude_m: f64,
    view: DVec3,
    sun: DVec3,
    max_order: usize,
    paths: u64,
    seed: u64,
) -> Vec<DVec3> {
    const BATCH: u64 = 4096;
    let batches = paths.div_ceil(BATCH);
    let camera = DVec3::new(0.0, 0.0, atm.bottom_radius_m + altitude_m);
    let mut orders = vec![DVec3::ZERO; max_order];
    for channel in 0..3 {
        // Extinction at the ground bounds it at every altitude (every layer
        // density is at most 1 there or, for ozone, at its peak).
        let majorant = atm.rayleigh_scattering[channel] + atm.mie_extinction[channel] + atm.ozone_absorption[channel];
        let sums: Vec<f64> = (0..batches)
            .into_par_iter()
            .map(|b| {
                let mut rng = Rng(seed ^ (b.wrapping_mul(0x2545_f491_4f6c_dd1d)) ^ (channel as u64) << 56);
                let mut sums = vec![0.0; max_order];
                for _ in 0..BATCH.min(paths - b * BATCH) {
                    trace(atm, lut, camera, view, sun, channel, majorant, &mut rng, &mut sums);
                }
                sums
            })
            .reduce(|| vec![0.0; max_order], |a, b| a.iter().zip(&b).map(|(x, y)| x + y).collect())
            .into_iter()
            .map(|s| s * atm.solar_irradiance[channel] / paths as f64)
            .collect();
        for (o, s) in orders.iter_mut().zip(sums) {
            o[channel] = s;
        }
    }
    orders
}

/// Sunlight reaching the camera through one path, added to `sums` by order,
/// per unit solar irradiance.
#[allow(clippy::too_many_arguments)]
fn trace(
    atm: &Atmosphere,
    lut: &OpticalDepthTable,
    camera: DVec3,
    view: DVec3,
    sun: DVec3,
    channel: usize,
    majorant: f64,
    rng: &mut Rng,
    sums: &mut [f64],
) {
    let (mut p, mut dir, mut weight) = (camera, view, 1.0);
    let sun_t = |q: DVec3| {
        let r = q.length();
        get_transmittance_to_sun(atm, lut, r, q.dot(sun) / r)[channel]
    };
    for sum in sums.iter_mut() {
        let (t_exit, ground) = exit(atm, p, dir);
        // Delta tracking to the next real collision, if any before t_exit.
        let mut t = 0.0;
        let collision = loop {
            t -= (1.0 - rng.next_f64()).ln() / majorant;
            if t >= t_exit {
                break None;
            }
            let q = p + dir * t;
            let (sigma_t, s_r, s_m) = medium(atm, q, channel);
            if rng.next_f64() * majorant < sigma_t {
                break Some((q, sigma_t, s_r, s_m));
            }
        };
        match collision {
            Some((q, sigma_t, s_r, s_m)) => {
                let sigma_s = s_r + s_m;
                if sigma_s <= 0.0 {
                    return;
                }
                weight *= sigma_s / sigma_t;
                let nu = dir.dot(sun);
                let phase = (s_r * rayleigh_phase_function(nu) + s_m * mie_phase_function(atm.mie_g, nu)) / sigma_s;
                *sum += weight * phase * sun_t(q);
                // The next direction: Rayleigh or Mie, each sampled exactly.
                let phi = 2.0 * PI * rng.next_f64();
                let cos_theta = if rng.next_f64() * sigma_s < s_r {
                    sample_rayleigh_cosine(rng)
                } else {
                    let g = atm.mie_g;
                    let mu = sample_henyey_greenstein_cosine(g, rng);
                    // Cornette-Shanks over Henyey-Greenstein: 1.5 (1 + mu^2) / (2 + g^2).
                    weight *= 1.5 * (1.0 + mu * mu) / (2.0 + g * g);
                    mu
                };
                p = q;
                dir = rotate(dir, cos_theta, phi);
            }
            None if ground => {
                let q = p + dir * t_exit;
                let n = q.normalize();
                let mu_s = n.dot(sun);
                weight *= atm.ground_albedo;
                if weight <= 0.0 {
                    return;
                }
                // Lambertian: radiance albedo / pi E mu_s; cosine-weighted
                // bounce, whose weight is the albedo.
                *sum += weight / PI * mu_s.max(0.0) * sun_t(q);
                p = n * atm.bottom_radius_m;
                dir = rotate(n, rng.next_f64().sqrt(), 2.0 * PI * rng.next_f64());
            }
            None => return,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::multiple_scattering::AtmosphereTables;
    use crate::reference::single_scattering::integrate_sky_ray;

    fn direction(zenith_deg: f64, azimuth_deg: f64) -> DVec3 {
        let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
        DVec3::new(z.sin() * a.sin(), z.sin() * a.cos(), z.cos())
    }

    /// The deterministic march (2000 steps) 1 m above the ground with the
    /// given sources: single scattering alone (the optical depth table) or
    /// with the multiple-scattering table (AtmosphereTables).
    fn march(atm: &Atmosphere, lut: &dyn SunTransmittance, view: DVec3, sun: DVec3) -> DVec3 {
        let planet_center = DVec3::new(0.0, 0.0, -(atm.bottom_radius_m + 1.0));
        integrate_sky_ray(atm, lut, planet_center, sun, view, 2000).inscatter
    }

    /// Orders converge: at noon the zenith's fifth order adds under 1 % in
    /// every channel (measured 0.00 / 0.07 / 0.50 %), and every order is
    /// smaller than the one before from the second on.
    #[test]
    fn orders_converge_at_the_zenith() {
        let atm = Atmosphere::default();
        let lut = OpticalDepthTable::build(&atm);
        let orders = sky_radiance_by_order(&atm, &lut, 1.0, DVec3::Z, DVec3::Z, 6, 200_000, 11);
        let total: DVec3 = orders.iter().sum();
        for c in 0..3 {
            assert!(orders[4][c] < 0.01 * total[c], "channel {c}: fifth order {} of {}", orders[4][c], total[c]);
            for n in 2..6 {
                assert!(orders[n][c] < orders[n - 1][c], "channel {c}: order {} {:?}", n + 1, orders);
            }
        }
    }

    /// The multiple-scattering table against this reference's first four
    /// orders (the issue's yardstick), 1 m above the ground, sun zenith 0 to
    /// 80 degrees, views at the zenith, 60 degrees from it towards, across
    /// and away from the sun, and 80 degrees from it away from the sun:
    /// within 5 % in every channel of every view, and at least half of
    /// single scattering's shortfall removed. With 400 000 paths the worst
    /// was 2.5 % (green, 80 degrees from the zenith away from a sun 80
    /// degrees from it; `accuracy_report` prints every view); Hillaire's
    /// isotropic second order was 6.3 % low there. This test's 150 000
    /// paths measure 2.1 / 2.7 / 2.6 % at worst (red / green / blue).
    #[test]
    fn multiple_scattering_table_against_the_reference() {
        let mut worst = [0.0f64; 3];
        for (sun_zenith, (vz, va), table, alone) in over_the_reference(&[0.0, 40.0, 80.0], 150_000) {
            for c in 0..3 {
                let (e_table, e_alone) = ((table[c] - 1.0).abs(), (alone[c] - 1.0).abs());
                let at = format!("sun zenith {sun_zenith}, view {vz}/{va}, channel {c}");
                assert!(e_table < 0.5 * e_alone, "{at}: table off by {e_table}, single scattering by {e_alone}");
                assert!(e_table < 0.05, "{at}: table off by {e_table}");
                worst[c] = worst[c].max(e_table);
            }
        }
        eprintln!("worst relative difference of the table, red / green / blue: {worst:?}");
    }

    /// (sun zenith, view, sky with the table / reference, single scattering
    /// / reference) for each sun zenith and each of ISSUE_VIEWS, against
    /// the reference's orders 1 to 4 with `paths` paths.
    fn over_the_reference(sun_zeniths: &[f64], paths: u64) -> Vec<(f64, (f64, f64), DVec3, DVec3)> {
        let atm = Atmosphere::default();
        let tables = AtmosphereTables::build(&atm);
        let single = OpticalDepthTable::build(&atm);
        let mut out = Vec::new();
        for &sun_zenith in sun_zeniths {
            let sun = direction(sun_zenith, 0.0);
            for (vz, va) in ISSUE_VIEWS {
                let view = direction(vz, va);
                let orders = sky_radiance_by_order(&atm, &tables.optical_depth, 1.0, view, sun, 4, paths, 5);
                let reference: DVec3 = orders.iter().sum();
                let (table, alone) = (march(&atm, &tables, view, sun), march(&atm, &single, view, sun));
                out.push((sun_zenith, (vz, va), table / reference, alone / reference));
            }
        }
        out
    }

    /// The views of the issue's accuracy goal: (zenith, azimuth from the
    /// sun) in degrees.
    const ISSUE_VIEWS: [(f64, f64); 5] = [(0.0, 0.0), (60.0, 0.0), (60.0, 90.0), (60.0, 180.0), (80.0, 180.0)];

    /// Prints BENCHMARKS.md's accuracy table: the table's sky over the
    /// reference's orders 1 to 4 (400 000 paths per view and channel), and
    /// single scattering's, from the noon sun to 6 degrees below the
    /// horizon. About a minute on two cores:
    /// `cargo test --release -p volsky --lib accuracy_report -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn accuracy_report() {
        let cell = |x: DVec3| format!("{:.3} / {:.3} / {:.3}", x.x, x.y, x.z);
        println!("| sun zenith | view | with the table | single scattering |");
        println!("|---:|---|---|---|");
        for (sun_zenith, (vz, va), table, alone) in over_the_reference(&[0.0, 40.0, 80.0, 90.0, 94.0, 96.0], 400_000) {
            println!("| {sun_zenith}° | {vz}° / {va}° | {} | {} |", cell(table), cell(alone));
        }
    }

    /// The first order is single scattering: the path tracer's order 1
    /// against the deterministic integral (4000 steps, the same table), to
    /// within its noise (2 %, about four standard deviations at 200 000
    /// paths), from the ground looking up and along the horizon.
    #[test]
    fn first_order_is_single_scattering() {
        let atm = Atmosphere::default();
        let lut = OpticalDepthTable::build(&atm);
        let sun = DVec3::new(0.0, 60f64.to_radians().sin(), 60f64.to_radians().cos());
        for view in [DVec3::Z, DVec3::new(0.0, 0.5f64.sqrt(), 0.5f64.sqrt()), DVec3::new(0.99, 0.0, 0.141).normalize()]
        {
            let mc = sky_radiance_by_order(&atm, &lut, 1.0, view, sun, 1, 200_000, 7)[0];
            let planet_center = DVec3::new(0.0, 0.0, -(atm.bottom_radius_m + 1.0));
            let exact = integrate_sky_ray(&atm, &lut, planet_center, sun, view, 4000).inscatter;
            for c in 0..3 {
                let e = (mc[c] / exact[c] - 1.0).abs();
                assert!(e < 0.02, "view {view}, channel {c}: path tracer {} integral {} ({e})", mc[c], exact[c]);
            }
        }
    }
}

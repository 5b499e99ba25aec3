//! What the GPU test files share.

use volsky::Context;

/// The adapter `Context::new` picks (lavapipe in CI). Without one: a panic
/// when CI or VOLSKY_REQUIRE_GPU is set (scripts/test sets it), else a
/// loud skip (None) on a developer's machine.
pub fn gpu() -> Option<Context> {
    match Context::new() {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            if std::env::var_os("CI").is_some() || std::env::var_os("VOLSKY_REQUIRE_GPU").is_some() {
                panic!("no GPU adapter, and CI/VOLSKY_REQUIRE_GPU forbids skipping: {e}");
            }
            eprintln!("SKIPPED: no GPU adapter ({e})");
            None
        }
    }
}

/// Sun, Ramamoorthi, Narasimhan and Nayar 2005, "A practical analytic
/// single scattering model for real time rendering": a point light of
/// intensity I at distance D from the viewer, at angle gamma from the
/// view ray, in a homogeneous medium (sigma_t, sigma_s, isotropic phase)
/// gives, over the ray's first T metres,
/// L = sigma_s I exp(-sigma_t D cos gamma) / (2 pi D sin gamma)
///     * integral from gamma/2 to xi_1 of exp(-sigma_t D sin gamma tan xi) dxi,
/// xi_1 = pi/4 + atan((T - D cos gamma) / (D sin gamma)) / 2: their F
/// function, here by Simpson's rule.
#[allow(dead_code)] // not every test file uses it
pub fn sun_2005_airlight(sigma_t: f64, sigma_s: f64, intensity: f64, d: f64, gamma: f64, t: f64) -> f64 {
    let a1 = sigma_t * d * gamma.sin();
    let (lo, hi) =
        (gamma / 2.0, std::f64::consts::FRAC_PI_4 + 0.5 * ((t - d * gamma.cos()) / (d * gamma.sin())).atan());
    let n = 20_000;
    let h = (hi - lo) / n as f64;
    let f = |xi: f64| (-a1 * xi.tan()).exp();
    let mut s = f(lo) + f(hi);
    for i in 1..n {
        s += f(lo + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sigma_s * intensity * (-sigma_t * d * gamma.cos()).exp() / (2.0 * std::f64::consts::PI * d * gamma.sin()) * s * h
        / 3.0
}

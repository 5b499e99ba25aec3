//! Twins of shaders/common/atmosphere.wgsl, in f64. Vectors are (R, G, B)
//! or (Rayleigh, Mie, ozone) as in the WGSL.

use super::math::*;
use super::multiple_scattering::MultipleScatteringTexel;
use crate::constants::{OPTICAL_DEPTH_LUT_HEIGHT, OPTICAL_DEPTH_LUT_STEPS, OPTICAL_DEPTH_LUT_WIDTH};
use crate::params::Atmosphere;
use glam::{DVec2, DVec3};

pub fn rgb(v: [f64; 3]) -> DVec3 {
    DVec3::from_array(v)
}

pub fn distance_to_top_atmosphere_boundary(atm: &Atmosphere, r: f64, mu: f64) -> f64 {
    let top = atm.top_radius_m;
    let discriminant = (top - r) * (top + r) + r * r * mu * mu;
    (-r * mu + safe_sqrt(discriminant)).max(0.0)
}

pub fn distance_to_bottom_atmosphere_boundary(atm: &Atmosphere, r: f64, mu: f64) -> f64 {
    let bottom = atm.bottom_radius_m;
    let discriminant = r * r * mu * mu - (r - bottom) * (r + bottom);
    (-r * mu - safe_sqrt(discriminant)).max(0.0)
}

pub fn ray_intersects_ground(atm: &Atmosphere, r: f64, mu: f64) -> bool {
    let bottom = atm.bottom_radius_m;
    mu < 0.0 && r * r * mu * mu - (r - bottom) * (r + bottom) >= 0.0
}

pub fn get_layer_densities(atm: &Atmosphere, h: f64) -> DVec3 {
    let hh = h.max(0.0);
    let rayleigh = (-hh / atm.rayleigh_scale_height_m).exp();
    let mie = (-hh / atm.mie_scale_height_m).exp();
    let ozone = (1.0 - (hh - atm.ozone_center_altitude_m).abs() / atm.ozone_half_width_m).max(0.0);
    DVec3::new(rayleigh, mie, ozone)
}

pub fn get_extinction(atm: &Atmosphere, densities: DVec3) -> DVec3 {
    rgb(atm.rayleigh_scattering) * densities.x
        + rgb(atm.mie_extinction) * densities.y
        + rgb(atm.ozone_absorption) * densities.z
}

pub fn compute_optical_depth_to_top_atmosphere_boundary(atm: &Atmosphere, r: f64, mu: f64, steps: u32) -> DVec3 {
    let d = distance_to_top_atmosphere_boundary(atm, r, mu);
    let dx = d / steps as f64;
    let mut column = DVec3::ZERO;
    for i in 0..=steps {
        let d_i = i as f64 * dx;
        let r_i = (d_i * d_i + 2.0 * r * mu * d_i + r * r).sqrt();
        let weight = if i == 0 || i == steps { 0.5 } else { 1.0 };
        column += get_layer_densities(atm, r_i - atm.bottom_radius_m) * (weight * dx);
    }
    column
}

pub fn optical_depth_lut_uv_from_r_mu(atm: &Atmosphere, r: f64, mu: f64) -> DVec2 {
    let (bottom, top) = (atm.bottom_radius_m, atm.top_radius_m);
    let big_h = (top * top - bottom * bottom).sqrt();
    let rho = safe_sqrt((r - bottom) * (r + bottom));
    let d = distance_to_top_atmosphere_boundary(atm, r, mu);
    let d_min = top - r;
    let d_max = rho + big_h;
    let x_mu = ((d - d_min) / (d_max - d_min).max(1e-3)).clamp(0.0, 1.0);
    let x_r = (rho / big_h).clamp(0.0, 1.0);
    DVec2::new(
        get_texture_coord_from_unit_range(x_mu, OPTICAL_DEPTH_LUT_WIDTH),
        get_texture_coord_from_unit_range(x_r, OPTICAL_DEPTH_LUT_HEIGHT),
    )
}

pub fn get_r_mu_from_optical_depth_lut_uv(atm: &Atmosphere, uv: DVec2) -> DVec2 {
    let (bottom, top) = (atm.bottom_radius_m, atm.top_radius_m);
    let x_mu = get_unit_range_from_texture_coord(uv.x, OPTICAL_DEPTH_LUT_WIDTH);
    let x_r = get_unit_range_from_texture_coord(uv.y, OPTICAL_DEPTH_LUT_HEIGHT);
    let big_h = (top * top - bottom * bottom).sqrt();
    let rho = big_h * x_r;
    let r = (rho * rho + bottom * bottom).sqrt();
    let d_min = top - r;
    let d_max = rho + big_h;
    let d = d_min + x_mu * (d_max - d_min);
    let mu = if d > 0.0 { clamp_cosine((big_h * big_h - rho * rho - d * d) / (2.0 * r * d)) } else { 1.0 };
    DVec2::new(r, mu)
}

/// The optical depth table on the CPU: texels of (column_R, column_M,
/// column_O), row-major, OPTICAL_DEPTH_LUT_WIDTH x OPTICAL_DEPTH_LUT_HEIGHT.
#[derive(Debug, Clone)]
pub struct OpticalDepthTable {
    pub texels: Vec<DVec3>,
}

impl OpticalDepthTable {
    /// Twin of the optical_depth_lut compute pass.
    pub fn build(atm: &Atmosphere) -> Self {
        let (w, h) = (OPTICAL_DEPTH_LUT_WIDTH, OPTICAL_DEPTH_LUT_HEIGHT);
        let mut texels = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let uv = DVec2::new((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
                let rm = get_r_mu_from_optical_depth_lut_uv(atm, uv);
                texels.push(compute_optical_depth_to_top_atmosphere_boundary(atm, rm.x, rm.y, OPTICAL_DEPTH_LUT_STEPS));
            }
        }
        Self { texels }
    }

    /// The table the GPU built, read back.
    pub fn from_gpu(texels: &[[f32; 4]]) -> Self {
        Self { texels: texels.iter().map(|t| DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64)).collect() }
    }

    fn load(&self, x: u32, y: u32) -> DVec3 {
        self.texels[(y * OPTICAL_DEPTH_LUT_WIDTH + x) as usize]
    }
}

/// The sun's light at a point as the scattering integrals need it: its
/// transmittance, from the table (the GPU's twin) or by direct integration
/// (ground truth), and, from the multiple-scattering tables where the
/// implementor has them (reference::multiple_scattering::AtmosphereTables),
/// light scattered twice or more and the sky's irradiance on the ground.
pub trait SunTransmittance: Sync {
    fn get_transmittance_to_sun(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3;
    /// The multiple-scattering table's texel times E_sun; zero for single
    /// scattering alone.
    fn get_multiple_scattering(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> MultipleScatteringTexel;
    /// Irradiance on a horizontal surface from the sky; zero without the tables.
    fn get_sky_irradiance(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3;
}

/// The optical depth table alone: single scattering, no sky light.
impl SunTransmittance for OpticalDepthTable {
    fn get_transmittance_to_sun(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        get_transmittance_to_sun(atm, self, r, mu_s)
    }

    fn get_multiple_scattering(&self, _: &Atmosphere, _: f64, _: f64) -> MultipleScatteringTexel {
        MultipleScatteringTexel::ZERO
    }

    fn get_sky_irradiance(&self, _: &Atmosphere, _: f64, _: f64) -> DVec3 {
        DVec3::ZERO
    }
}

/// Direct integration of the optical depth towards the sun with `steps`
/// trapezoidal intervals, with the same horizon fade as the table lookup.
pub struct ExactTransmittance {
    pub steps: u32,
}

/// Direct integration alone: single scattering, no sky light.
impl SunTransmittance for ExactTransmittance {
    fn get_transmittance_to_sun(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        let column = compute_optical_depth_to_top_atmosphere_boundary(atm, r, mu_s, self.steps);
        transmittance_from_optical_depth(atm, column) * sun_visible_fraction(atm, r, mu_s)
    }

    fn get_multiple_scattering(&self, _: &Atmosphere, _: f64, _: f64) -> MultipleScatteringTexel {
        MultipleScatteringTexel::ZERO
    }

    fn get_sky_irradiance(&self, _: &Atmosphere, _: f64, _: f64) -> DVec3 {
        DVec3::ZERO
    }
}

/// Twin of WGSL lut_bilinear: a table of `size` texels, read through
/// `load(x, y)`, at texture coordinate uv.
pub fn lut_bilinear(load: &dyn Fn(u32, u32) -> DVec3, uv: DVec2, size: (u32, u32)) -> DVec3 {
    let t = lut_bilinear_taps(uv, size);
    let a = load(t.i0.0, t.i0.1).lerp(load(t.i1.0, t.i0.1), t.f.x);
    let b = load(t.i0.0, t.i1.1).lerp(load(t.i1.0, t.i1.1), t.f.x);
    a.lerp(b, t.f.y)
}

/// Twin of WGSL BilinearTaps: the corner texels (x, y) and the weights of a
/// bilinear lookup.
pub struct BilinearTaps {
    pub i0: (u32, u32),
    pub i1: (u32, u32),
    pub f: DVec2,
}

/// Twin of WGSL lut_bilinear_taps: uv in a table of `size` texels, clamped
/// to its edge texels.
pub fn lut_bilinear_taps(uv: DVec2, size: (u32, u32)) -> BilinearTaps {
    let n = DVec2::new(size.0 as f64, size.1 as f64);
    let x = (uv * n - 0.5).clamp(DVec2::ZERO, n - 1.0);
    let (x0, y0) = (x.x.floor() as u32, x.y.floor() as u32);
    BilinearTaps { i0: (x0, y0), i1: ((x0 + 1).min(size.0 - 1), (y0 + 1).min(size.1 - 1)), f: x - x.floor() }
}

pub fn get_optical_depth_to_top_atmosphere_boundary(
    atm: &Atmosphere,
    lut: &OpticalDepthTable,
    r: f64,
    mu: f64,
) -> DVec3 {
    let size = (OPTICAL_DEPTH_LUT_WIDTH, OPTICAL_DEPTH_LUT_HEIGHT);
    lut_bilinear(&|x, y| lut.load(x, y), optical_depth_lut_uv_from_r_mu(atm, r, mu), size)
}

pub fn transmittance_from_optical_depth(atm: &Atmosphere, column: DVec3) -> DVec3 {
    let tau = rgb(atm.rayleigh_scattering) * column.x
        + rgb(atm.mie_extinction) * column.y
        + rgb(atm.ozone_absorption) * column.z;
    DVec3::new((-tau.x).exp(), (-tau.y).exp(), (-tau.z).exp())
}

pub fn get_transmittance_to_top_atmosphere_boundary(
    atm: &Atmosphere,
    lut: &OpticalDepthTable,
    r: f64,
    mu: f64,
) -> DVec3 {
    transmittance_from_optical_depth(atm, get_optical_depth_to_top_atmosphere_boundary(atm, lut, r, mu))
}

/// Transmittance over the first `d` metres of the ray from (r, mu), from two
/// table lookups (Bruneton 2017): the ratio of the transmittances to the top
/// of the atmosphere from both ends, taken looking down (-mu) when the ray
/// meets the ground sphere so that neither lookup crosses the planet.
pub fn get_transmittance_along_ray(
    atm: &Atmosphere,
    lut: &OpticalDepthTable,
    r: f64,
    mu: f64,
    d: f64,
    hits_ground: bool,
) -> DVec3 {
    let r_d = (d * d + 2.0 * r * mu * d + r * r).sqrt().clamp(atm.bottom_radius_m, atm.top_radius_m);
    let mu_d = clamp_cosine((r * mu + d) / r_d);
    let r0 = r.min(atm.top_radius_m);
    let column = if hits_ground {
        get_optical_depth_to_top_atmosphere_boundary(atm, lut, r_d, -mu_d)
            - get_optical_depth_to_top_atmosphere_boundary(atm, lut, r0, -mu)
    } else {
        get_optical_depth_to_top_atmosphere_boundary(atm, lut, r0, mu)
            - get_optical_depth_to_top_atmosphere_boundary(atm, lut, r_d, mu_d)
    };
    transmittance_from_optical_depth(atm, column.max(DVec3::ZERO))
}

/// The smoothstep factor of get_transmittance_to_sun: fraction of the sun
/// disk above the horizon.
pub fn sun_visible_fraction(atm: &Atmosphere, r: f64, mu_s: f64) -> f64 {
    let sin_theta_h = (atm.bottom_radius_m / r).min(1.0);
    let cos_theta_h = -safe_sqrt(1.0 - sin_theta_h * sin_theta_h);
    let edge = sin_theta_h * atm.sun_angular_radius_rad();
    smoothstep(-edge, edge, mu_s - cos_theta_h)
}

pub fn get_transmittance_to_sun(atm: &Atmosphere, lut: &OpticalDepthTable, r: f64, mu_s: f64) -> DVec3 {
    get_transmittance_to_top_atmosphere_boundary(atm, lut, r, mu_s) * sun_visible_fraction(atm, r, mu_s)
}

pub fn rayleigh_phase_function(nu: f64) -> f64 {
    3.0 / (16.0 * PI) * (1.0 + nu * nu)
}

pub fn mie_phase_function(g: f64, nu: f64) -> f64 {
    let k = 3.0 / (8.0 * PI) * (1.0 - g * g) / (2.0 + g * g);
    k * (1.0 + nu * nu) / (1.0 + g * g - 2.0 * g * nu).max(1e-6).powf(1.5)
}

pub fn sun_disk_radiance(atm: &Atmosphere, nu: f64) -> DVec3 {
    let a = atm.sun_angular_radius_rad();
    if nu < a.cos() {
        DVec3::ZERO
    } else {
        rgb(atm.solar_irradiance) / (PI * a * a)
    }
}

/// Worst relative transmittance error of a table over a grid of (h, mu)
/// that avoids texel centres, where T > 1e-3.
pub fn table_worst_relative_error(atm: &Atmosphere, table: &OpticalDepthTable) -> f64 {
    let mut worst: f64 = 0.0;
    for hi in 0..37 {
        let h = (atm.top_radius_m - atm.bottom_radius_m) * (hi as f64 + 0.37) / 37.0;
        let r = atm.bottom_radius_m + h;
        let mu_horizon = -safe_sqrt(1.0 - (atm.bottom_radius_m / r).powi(2));
        for mi in 0..101 {
            let x = (mi as f64 + 0.29) / 101.0;
            let mu = mu_horizon + (1.0 - mu_horizon) * x * x;
            let exact = transmittance_from_optical_depth(
                atm,
                compute_optical_depth_to_top_atmosphere_boundary(atm, r, mu, 4000),
            );
            let approx = get_transmittance_to_top_atmosphere_boundary(atm, table, r, mu);
            for c in 0..3 {
                if exact[c] > 1e-3 {
                    worst = worst.max(((approx[c] - exact[c]) / exact[c]).abs());
                }
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Transmittance along rays from the table (two lookups) against direct
    /// integration of the extinction, for rays up, level, down to the
    /// ground and grazing it, over lengths from 200 m to the ray's end.
    #[test]
    fn transmittance_along_ray_matches_direct_integration() {
        let atm = Atmosphere::default();
        let table = OpticalDepthTable::build(&atm);
        let mut worst: f64 = 0.0;
        for &h in &[2.0, 300.0, 1_500.0, 9_000.0, 40_000.0] {
            let r = atm.bottom_radius_m + h;
            let mu_horizon = -safe_sqrt(1.0 - (atm.bottom_radius_m / r).powi(2));
            for &mu in &[1.0, 0.3, 0.05, 0.0, mu_horizon + 2e-3, mu_horizon - 2e-3, -0.2, -1.0] {
                let hits = ray_intersects_ground(&atm, r, mu);
                let end = if hits {
                    distance_to_bottom_atmosphere_boundary(&atm, r, mu)
                } else {
                    distance_to_top_atmosphere_boundary(&atm, r, mu)
                };
                for &f in &[0.0, 0.001, 0.05, 0.3, 0.7, 1.0] {
                    let d = (end * f).max(200.0f64.min(end));
                    let steps = 4000;
                    let dx = d / steps as f64;
                    let mut tau = DVec3::ZERO;
                    for i in 0..steps {
                        let x = (i as f64 + 0.5) * dx;
                        let r_x = (x * x + 2.0 * r * mu * x + r * r).sqrt();
                        tau += get_extinction(&atm, get_layer_densities(&atm, r_x - atm.bottom_radius_m)) * dx;
                    }
                    let exact = DVec3::new((-tau.x).exp(), (-tau.y).exp(), (-tau.z).exp());
                    let lut = get_transmittance_along_ray(&atm, &table, r, mu, d, hits);
                    for c in 0..3 {
                        if exact[c] > 1e-3 {
                            let err = (lut[c] - exact[c]).abs() / exact[c];
                            // Each lookup carries the table's own error (0.4 % at worst).
                            assert!(err < 0.01, "h {h} mu {mu} d {d}: {lut} vs {exact}");
                            worst = worst.max(err);
                        }
                    }
                }
            }
        }
        eprintln!("worst relative transmittance error along rays: {worst:.5}");
    }

    /// Zenith optical depth of the exponential layers in closed form:
    /// sum beta_i H_i (1 - exp(-(top - R) / H_i)); the ozone tent's column is
    /// its area, half_width (when the tent lies inside the atmosphere).
    #[test]
    fn zenith_optical_depth_matches_closed_form() {
        let atm = Atmosphere::default();
        let column = compute_optical_depth_to_top_atmosphere_boundary(&atm, atm.bottom_radius_m, 1.0, 20_000);
        let thickness = atm.top_radius_m - atm.bottom_radius_m;
        let exp_column = |h: f64| h * (1.0 - (-thickness / h).exp());
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(column.x, exp_column(atm.rayleigh_scale_height_m)) < 1e-5, "{}", column.x);
        assert!(rel(column.y, exp_column(atm.mie_scale_height_m)) < 1e-5, "{}", column.y);
        assert!(rel(column.z, atm.ozone_half_width_m) < 1e-5, "{}", column.z);
        // And as optical depth per channel.
        let tau = transmittance_from_optical_depth(&atm, column);
        for c in 0..3 {
            let expected = atm.rayleigh_scattering[c] * exp_column(atm.rayleigh_scale_height_m)
                + atm.mie_extinction[c] * exp_column(atm.mie_scale_height_m)
                + atm.ozone_absorption[c] * atm.ozone_half_width_m;
            assert!(rel(-tau[c].ln(), expected) < 1e-5);
        }
    }

    /// Ozone tent closed form at an off-centre altitude: from h0 inside the
    /// upper half of the tent, the column is the area of the remaining triangle.
    #[test]
    fn ozone_tent_partial_column() {
        let atm = Atmosphere::default();
        let h0 = atm.ozone_center_altitude_m + 5_000.0;
        let column = compute_optical_depth_to_top_atmosphere_boundary(&atm, atm.bottom_radius_m + h0, 1.0, 20_000);
        let remaining = atm.ozone_half_width_m - 5_000.0;
        let expected = 0.5 * remaining * (remaining / atm.ozone_half_width_m);
        assert!(((column.z - expected) / expected).abs() < 1e-5, "{} vs {expected}", column.z);
    }

    fn integrate_sphere(f: impl Fn(f64) -> f64) -> f64 {
        // Integral over the sphere of f(cos theta): 2 pi int_{-1}^{1} f(nu) dnu (Simpson).
        let n = 200_000;
        let h = 2.0 / n as f64;
        let mut s = f(-1.0) + f(1.0);
        for i in 1..n {
            let x = -1.0 + i as f64 * h;
            s += f(x) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        2.0 * PI * s * h / 3.0
    }

    #[test]
    fn phase_functions_integrate_to_one() {
        assert!((integrate_sphere(rayleigh_phase_function) - 1.0).abs() < 1e-4);
        for g in [0.0, 0.5, 0.8, -0.3] {
            let total = integrate_sphere(|nu| mie_phase_function(g, nu));
            assert!((total - 1.0).abs() < 1e-4, "g = {g}: {total}");
        }
    }

    #[test]
    fn lut_mapping_round_trips() {
        let atm = Atmosphere::default();
        for &h in &[0.0, 10.0, 1_000.0, 30_000.0, 59_000.0] {
            let r = atm.bottom_radius_m + h;
            let mu_horizon = -safe_sqrt(1.0 - (atm.bottom_radius_m / r).powi(2));
            for k in 0..=20 {
                let mu = mu_horizon + (1.0 - mu_horizon) * k as f64 / 20.0;
                let back = get_r_mu_from_optical_depth_lut_uv(&atm, optical_depth_lut_uv_from_r_mu(&atm, r, mu));
                assert!((back.x - r).abs() < 1e-3, "r {r} -> {}", back.x);
                assert!((back.y - mu).abs() < 1e-6, "mu {mu} -> {} at h {h}", back.y);
            }
        }
    }

    /// Table vs direct integration (CPU-built table; the GPU table is checked
    /// the same way in the GPU tests): <= 0.5 % relative error in
    /// transmittance wherever T > 1e-3, off the texel centres.
    #[test]
    fn table_matches_direct_integration() {
        let atm = Atmosphere::default();
        let table = OpticalDepthTable::build(&atm);
        let worst = table_worst_relative_error(&atm, &table);
        assert!(worst <= 5e-3, "worst relative error {worst}");
    }
}

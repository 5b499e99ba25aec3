//! The three channels as spectral bands, and the display's colour matrix.
//!
//! volsky carries light in three channels, nominally 680, 550 and 440 nm.
//! Read as point samples of the spectrum and shown as sRGB's primaries,
//! they miss what lies between them: ozone's Chappuis band peaks near 600
//! nm, where the red channel sees little of it at 680 nm, and that absorption
//! is what turns the twilight sky blue rather than lavender.
//!
//! So each channel is a band: the hat function of linear interpolation
//! through the three wavelengths (held flat beyond the outer two) times the
//! eye's total response x̄ + ȳ + z̄, `band_response`. A channel's radiance
//! is the band's mean of the spectral radiance. Its coefficients (Rayleigh
//! scattering, ozone absorption) are band means weighted by the sunlight
//! they act on, band_response times the solar spectrum, which is what
//! makes the band's mean transmittance equal exp(-mean optical depth) to
//! first order. A surface's albedo is the same weighted mean.
//!
//! The display needs XYZ from the three band means, which no spectral
//! reconstruction gives exactly. `CHANNELS_TO_XYZ` is the least-squares
//! matrix over training spectra, as a camera's colour-correction matrix is:
//! the sky of Bruneton 2017's Earth at 18 wavelengths (his solar and ozone
//! tables) from noon to 6° below the horizon, and four ground spectra under
//! its sun and sky. `fit_channels_to_xyz` recomputes it, and a test holds
//! the constants to it; the study `spectral_colour_report` prints how far
//! the displayed colours are from the spectrum's.

use glam::{DMat3, DVec2, DVec3};

pub use crate::params::SOLAR_IRRADIANCE_BANDS;

/// The channels' nominal wavelengths (the hats' peaks). units: nm
pub const CHANNEL_WAVELENGTHS_NM: [f64; 3] = [680.0, 550.0, 440.0];

/// CIE 1931 XYZ of a channel radiance triple: the least-squares fit of
/// `fit_channels_to_xyz` (rows X, Y, Z). units: 1 per W m^-2 sr^-1 nm^-1 of
/// channel radiance, in XYZ per W m^-2 sr^-1 (multiply Y by 683 lm W^-1 for
/// luminance)
pub const CHANNELS_TO_XYZ: [[f64; 3]; 3] =
    [[66.372, 22.879, 17.193], [28.192, 75.228, 5.1981], [8.6531, -8.0581, 108.38]];

/// Linear sRGB (D65) from CIE XYZ.
pub const XYZ_TO_LINEAR_SRGB: [[f64; 3]; 3] =
    [[3.2406, -1.5372, -0.4986], [-0.9689, 1.8758, 0.0415], [0.0557, -0.2040, 1.0570]];

/// Bruneton 2017's solar irradiance above the atmosphere, 360 to 830 nm in
/// 10 nm steps. units: W m^-2 nm^-1
const SOLAR_IRRADIANCE: [f64; 48] = [
    1.11776, 1.14259, 1.01249, 1.14716, 1.72765, 1.73054, 1.6887, 1.61253, 1.91198, 2.03474, 2.02042, 2.02212, 1.93377,
    1.95809, 1.91686, 1.8298, 1.8685, 1.8931, 1.85149, 1.8504, 1.8341, 1.8345, 1.8147, 1.78158, 1.7533, 1.6965,
    1.68194, 1.64654, 1.6048, 1.52143, 1.55622, 1.5113, 1.474, 1.4482, 1.41018, 1.36775, 1.34188, 1.31429, 1.28303,
    1.26758, 1.2367, 1.2082, 1.18737, 1.14683, 1.12362, 1.1058, 1.07124, 1.04992,
];

/// Bruneton 2017's ozone absorption cross-section, 360 to 830 nm in 10 nm
/// steps. units: m^2
const OZONE_CROSS_SECTION: [f64; 48] = [
    1.18e-27, 2.182e-28, 2.818e-28, 6.636e-28, 1.527e-27, 2.763e-27, 5.52e-27, 8.451e-27, 1.582e-26, 2.316e-26,
    3.669e-26, 4.924e-26, 7.752e-26, 9.016e-26, 1.48e-25, 1.602e-25, 2.139e-25, 2.755e-25, 3.091e-25, 3.5e-25,
    4.266e-25, 4.672e-25, 4.398e-25, 4.701e-25, 5.019e-25, 4.305e-25, 3.74e-25, 3.215e-25, 2.662e-25, 2.238e-25,
    1.852e-25, 1.473e-25, 1.209e-25, 9.423e-26, 7.455e-26, 6.566e-26, 5.105e-26, 4.15e-26, 4.228e-26, 3.237e-26,
    2.451e-26, 2.801e-26, 2.534e-26, 1.624e-26, 1.465e-26, 2.078e-26, 1.383e-26, 7.105e-27,
];

/// Bruneton 2017's ozone: 300 Dobson units spread over his 15 km-wide
/// profile's peak density. units: m^-3
const OZONE_PEAK_DENSITY: f64 = 300.0 * 2.687e20 / 15_000.0;

/// Rayleigh scattering at sea level is this over lambda^4 (lambda in um). units: m^-1 um^4
const RAYLEIGH_SCATTERING_UM4: f64 = 1.24062e-6;

/// Where band means are summed: 1 nm midpoint sums over the visible. units: nm
const VISIBLE_NM: std::ops::Range<u32> = 380..780;

fn tabulated(table: &[f64; 48], nm: f64) -> f64 {
    let x = ((nm - 360.0) / 10.0).clamp(0.0, 47.0);
    let i = (x.floor() as usize).min(46);
    table[i] + (table[i + 1] - table[i]) * (x - i as f64)
}

pub fn solar_irradiance(nm: f64) -> f64 {
    tabulated(&SOLAR_IRRADIANCE, nm)
}

pub fn ozone_absorption(nm: f64) -> f64 {
    tabulated(&OZONE_CROSS_SECTION, nm) * OZONE_PEAK_DENSITY
}

pub fn rayleigh_scattering(nm: f64) -> f64 {
    RAYLEIGH_SCATTERING_UM4 / (nm / 1000.0).powi(4)
}

fn lobe(x: f64, mu: f64, s1: f64, s2: f64) -> f64 {
    let s = if x < mu { s1 } else { s2 };
    (-0.5 * ((x - mu) / s).powi(2)).exp()
}

/// CIE 1931 2° colour-matching functions, the multi-lobe fit of Wyman,
/// Sloan and Shirley 2013.
pub fn cie_xyz(nm: f64) -> DVec3 {
    let l = nm;
    DVec3::new(
        1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) - 0.065 * lobe(l, 501.1, 20.4, 26.2),
        0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1),
        1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8),
    )
}

/// The hat function of channel k: linear interpolation through the three
/// wavelengths, flat beyond the outer two. units: 1
pub fn hat(k: usize, nm: f64) -> f64 {
    let [r, g, b] = CHANNEL_WAVELENGTHS_NM;
    match k {
        0 => ((nm - g) / (r - g)).clamp(0.0, 1.0),
        1 if nm >= g => ((r - nm) / (r - g)).clamp(0.0, 1.0),
        1 => ((nm - b) / (g - b)).clamp(0.0, 1.0),
        _ => ((g - nm) / (g - b)).clamp(0.0, 1.0),
    }
}

/// Channel k's spectral response: its hat times the eye's total response.
pub fn band_response(k: usize, nm: f64) -> f64 {
    let c = cie_xyz(nm);
    hat(k, nm) * (c.x + c.y + c.z)
}

/// The band mean of f over channel k, weighted by band_response times
/// `weight`.
pub fn band_mean(k: usize, f: &dyn Fn(f64) -> f64, weight: &dyn Fn(f64) -> f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for i in VISIBLE_NM {
        let nm = i as f64 + 0.5;
        let w = band_response(k, nm) * weight(nm);
        num += w * f(nm);
        den += w;
    }
    num / den
}

/// A coefficient (or albedo) per channel: band means weighted by sunlight.
pub fn band_coefficients(f: &dyn Fn(f64) -> f64) -> [f64; 3] {
    [0, 1, 2].map(|k| band_mean(k, f, &solar_irradiance))
}

/// A radiance or irradiance per channel: plain band means.
pub fn band_radiance(f: &dyn Fn(f64) -> f64) -> [f64; 3] {
    [0, 1, 2].map(|k| band_mean(k, f, &|_| 1.0))
}

/// Bruneton 2017's Earth with each channel a band (the defaults of
/// params::Atmosphere, to the digits they are written with).
pub fn bruneton_earth_bands() -> crate::params::Atmosphere {
    crate::params::Atmosphere {
        rayleigh_scattering: band_coefficients(&rayleigh_scattering),
        ozone_absorption: band_coefficients(&ozone_absorption),
        solar_irradiance: band_radiance(&solar_irradiance),
        ..crate::params::Atmosphere::default()
    }
}

/// Bruneton 2017's Earth sampled at three wavelengths (the spectrum's
/// truth, three at a time).
pub fn bruneton_earth_at(nm: [f64; 3]) -> crate::params::Atmosphere {
    crate::params::Atmosphere {
        rayleigh_scattering: nm.map(rayleigh_scattering),
        ozone_absorption: nm.map(ozone_absorption),
        solar_irradiance: nm.map(solar_irradiance),
        ..crate::params::Atmosphere::default()
    }
}

pub fn mat3(rows: &[[f64; 3]; 3]) -> DMat3 {
    DMat3::from_cols_array_2d(rows).transpose()
}

/// CIE 1976 u'v' chromaticity.
pub fn uv(xyz: DVec3) -> DVec2 {
    let d = xyz.x + 15.0 * xyz.y + 3.0 * xyz.z;
    DVec2::new(4.0 * xyz.x / d, 9.0 * xyz.y / d)
}

/// Training and test spectra: each a channel triple and the XYZ of its
/// spectrum.
pub struct ColourSample {
    pub label: String,
    pub channels: DVec3,
    pub xyz: DVec3,
}

/// Reflectance spectra of four grounds (smooth curves of their shape:
/// vegetation with its red edge, dry soil, rock, snow). units: 1
fn ground_reflectance(kind: usize, nm: f64) -> f64 {
    let s = |x: f64| 1.0 / (1.0 + (-x).exp());
    match kind {
        0 => 0.04 + 0.06 * (-0.5 * ((nm - 555.0) / 30.0).powi(2)).exp() + 0.4 * s((nm - 715.0) / 12.0),
        1 => 0.08 + 0.25 * s((nm - 560.0) / 60.0),
        2 => 0.22 + 0.04 * (nm - 380.0) / 400.0,
        _ => 0.9 - 0.05 * (nm - 380.0) / 400.0,
    }
}

/// The samples: the sky 200 m up at suns `sun_elevations_deg` (views from
/// the zenith to 2° above the horizon, towards the sun, across and away),
/// and for suns above the horizon the sunlight and the four grounds lit by
/// sun and sky, 200 m up; and the sun above the atmosphere. The truth is
/// the spectrum at 18 wavelengths, 395 to 735 nm, in batches of three
/// through the same CPU twin; the channels are the band atmosphere
/// `channels_atmosphere`. `steps` is the march's step count.
pub fn colour_samples(
    channels_atmosphere: &crate::params::Atmosphere,
    truth_atmosphere: &dyn Fn([f64; 3]) -> crate::params::Atmosphere,
    sun_elevations_deg: &[f64],
    steps: u32,
) -> Vec<ColourSample> {
    use super::multiple_scattering::AtmosphereTables;
    use super::single_scattering::integrate_sky_ray;
    let altitude = 200.0;
    let mut views = vec![];
    for e in [90.0, 45.0, 20.0, 10.0, 5.0, 2.0] {
        for a in [0.0, 60.0, 120.0, 180.0] {
            views.push((e, a));
        }
    }
    let dir = |e: f64, a: f64| {
        let (e, a) = (f64::to_radians(e), f64::to_radians(a));
        DVec3::new(e.cos() * a.sin(), e.cos() * a.cos(), e.sin())
    };
    // Per sun: the sky's radiance per view, the ground's irradiance, and the
    // sun's irradiance at normal incidence.
    let light = |atm: &crate::params::Atmosphere| -> Vec<(Vec<DVec3>, DVec3, DVec3)> {
        let tables = AtmosphereTables::build(atm);
        let planet_center = DVec3::new(0.0, 0.0, -(atm.bottom_radius_m + altitude));
        let r = atm.bottom_radius_m + altitude;
        sun_elevations_deg
            .iter()
            .map(|&sun_e| {
                let sun = dir(sun_e, 0.0);
                let sky = views
                    .iter()
                    .map(|&(e, a)| integrate_sky_ray(atm, &tables, planet_center, sun, dir(e, a), steps).inscatter)
                    .collect();
                let mu_s = sun.z;
                let sunlight = super::atmosphere::get_transmittance_to_sun(atm, &tables.optical_depth, r, mu_s)
                    * DVec3::from(atm.solar_irradiance);
                let sky_irradiance =
                    super::multiple_scattering::get_sky_irradiance(atm, &tables.sky_irradiance, r, mu_s);
                (sky, sunlight * mu_s.max(0.0) + sky_irradiance, sunlight)
            })
            .collect()
    };
    let bands: Vec<f64> = (0..18).map(|i| 395.0 + 20.0 * i as f64).collect();
    let ground_albedos: Vec<DVec3> =
        (0..4).map(|g| DVec3::from(band_coefficients(&|nm| ground_reflectance(g, nm)))).collect();
    let mut truth_sky = vec![vec![DVec3::ZERO; views.len()]; sun_elevations_deg.len()];
    let mut truth_ground = vec![[DVec3::ZERO; 4]; sun_elevations_deg.len()];
    let mut truth_sun = vec![DVec3::ZERO; sun_elevations_deg.len()];
    let mut truth_space = DVec3::ZERO;
    for batch in bands.chunks(3) {
        let nm = [batch[0], batch[1], batch[2]];
        let atm = truth_atmosphere(nm);
        for (l, e) in nm.iter().zip(atm.solar_irradiance) {
            truth_space += cie_xyz(*l) * (20.0 * e);
        }
        for (s, (sky, irradiance, sunlight)) in light(&atm).into_iter().enumerate() {
            for c in 0..3 {
                let cmf = cie_xyz(nm[c]) * 20.0;
                truth_sun[s] += cmf * sunlight[c];
                for (v, l) in sky.iter().enumerate() {
                    truth_sky[s][v] += cmf * l[c];
                }
                for (g, t) in truth_ground[s].iter_mut().enumerate() {
                    *t += cmf * (ground_reflectance(g, nm[c]) * irradiance[c] / std::f64::consts::PI);
                }
            }
        }
    }
    let mut samples = vec![ColourSample {
        label: "the sun above the atmosphere".into(),
        channels: DVec3::from(channels_atmosphere.solar_irradiance),
        xyz: truth_space,
    }];
    for (s, (sky, irradiance, sunlight)) in light(channels_atmosphere).into_iter().enumerate() {
        let sun_e = sun_elevations_deg[s];
        for (v, l) in sky.into_iter().enumerate() {
            let (e, a) = views[v];
            samples.push(ColourSample {
                label: format!("sky, sun {sun_e}°, view {e}° up, {a}° from the sun"),
                channels: l,
                xyz: truth_sky[s][v],
            });
        }
        if sun_e > 0.0 {
            samples.push(ColourSample {
                label: format!("sunlight, sun {sun_e}°"),
                channels: sunlight,
                xyz: truth_sun[s],
            });
            for (g, (xyz, albedo)) in truth_ground[s].iter().zip(&ground_albedos).enumerate() {
                samples.push(ColourSample {
                    label: format!("ground {g}, sun {sun_e}°"),
                    channels: *albedo * irradiance / std::f64::consts::PI,
                    xyz: *xyz,
                });
            }
        }
    }
    samples
}

/// The least-squares matrix from channels to XYZ over `samples`, each
/// weighted by 1 / |XYZ|^2 (relative error, so that dim skies count).
pub fn fit_channels_to_xyz(samples: &[ColourSample]) -> DMat3 {
    let mut normal = DMat3::ZERO;
    let mut rhs = [DVec3::ZERO; 3];
    for s in samples {
        let (c, w) = (s.channels, 1.0 / s.xyz.length_squared());
        normal += DMat3::from_cols(c * c.x, c * c.y, c * c.z) * w;
        for (row, r) in rhs.iter_mut().enumerate() {
            *r += c * (s.xyz[row] * w);
        }
    }
    let inverse = normal.inverse();
    DMat3::from_cols(inverse * rhs[0], inverse * rhs[1], inverse * rhs[2]).transpose()
}

/// The training suns of the fit. units: deg
pub const FIT_SUN_ELEVATIONS_DEG: [f64; 7] = [70.0, 20.0, 5.0, 1.0, -1.0, -3.0, -5.0];

#[cfg(test)]
mod tests {
    use super::*;

    fn worst_uv(samples: &[ColourSample], m: DMat3) -> (f64, String) {
        samples
            .iter()
            .map(|s| ((uv(m * s.channels) - uv(s.xyz)).length(), s.label.clone()))
            .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// The defaults of params::Atmosphere are Bruneton 2017's Earth in
    /// bands, to the four digits they are written with.
    #[test]
    fn default_atmosphere_is_bruneton_earth_in_bands() {
        let (a, b) = (crate::params::Atmosphere::default(), bruneton_earth_bands());
        for (name, x, y) in [
            ("rayleigh_scattering", a.rayleigh_scattering, b.rayleigh_scattering),
            ("ozone_absorption", a.ozone_absorption, b.ozone_absorption),
            ("solar_irradiance", a.solar_irradiance, b.solar_irradiance),
        ] {
            for k in 0..3 {
                assert!((x[k] / y[k] - 1.0).abs() < 5e-4, "{name}[{k}]: default {} band mean {}", x[k], y[k]);
            }
        }
    }

    /// CHANNELS_TO_XYZ is the fit it claims to be, and what it shows: the
    /// training sky within 0.008 of the spectrum's u'v' from noon to 5°
    /// below the horizon (measured 0.0075 worst), twilight's 3° below
    /// within 0.005 (measured 0.0044; shown as sRGB primaries the point
    /// samples were 0.033 off, the lavender), the grounds and sunlight within
    /// 0.0095 (0.0086), and luminance within 10 % (the worst, vegetation
    /// under a high sun: 0.912); and the sun above the atmosphere within
    /// 0.004 of its spectrum's colour (0.0030).
    #[test]
    fn channels_to_xyz_is_the_fit_of_the_spectrum() {
        let atm = crate::params::Atmosphere::default();
        let samples = colour_samples(&atm, &bruneton_earth_at, &FIT_SUN_ELEVATIONS_DEG, 300);
        let fit = fit_channels_to_xyz(&samples);
        let m = mat3(&CHANNELS_TO_XYZ);
        for (row, expected) in CHANNELS_TO_XYZ.iter().enumerate() {
            for (k, e) in expected.iter().enumerate() {
                let got = fit.row(row)[k];
                assert!((got - e).abs() < 1e-3, "CHANNELS_TO_XYZ[{row}][{k}]: {e}, the fit gives {got}");
            }
        }
        let error = |s: &ColourSample| (uv(m * s.channels) - uv(s.xyz)).length();
        for s in &samples {
            let bound = match () {
                _ if !s.label.starts_with("sky") => 0.0095,
                _ if s.label.contains("sun -3°") => 0.005,
                _ => 0.008,
            };
            assert!(error(s) < bound, "{}: u'v' {:.4} off the spectrum's (at most {bound})", s.label, error(s));
            let y = (m * s.channels).y / s.xyz.y;
            assert!((0.9..1.1).contains(&y), "{}: luminance {y:.3} of the spectrum's", s.label);
        }
        let mut sun = DVec3::ZERO;
        for i in VISIBLE_NM {
            sun += cie_xyz(i as f64 + 0.5) * solar_irradiance(i as f64 + 0.5);
        }
        let shown = m * DVec3::from(atm.solar_irradiance);
        let d = (uv(shown) - uv(sun)).length();
        assert!(d < 0.004, "the sun above the atmosphere: u'v' {d:.4} off its spectrum's");
    }

    /// `cargo test --release -p volsky --lib spectral_colour_report -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn spectral_colour_report() {
        let suns = [70.0, 45.0, 20.0, 10.0, 5.0, 2.0, 1.0, 0.0, -1.0, -2.0, -3.0, -4.0, -5.0, -6.0];
        let bands = crate::params::Atmosphere::default();
        println!(
            "default atmosphere: rayleigh {:?} ozone {:?} solar {:?}",
            bands.rayleigh_scattering, bands.ozone_absorption, bands.solar_irradiance
        );
        let train = colour_samples(&bands, &bruneton_earth_at, &FIT_SUN_ELEVATIONS_DEG, 300);
        let fit = fit_channels_to_xyz(&train);
        println!("fit rows {:?}", fit.transpose().to_cols_array_2d());
        let srgb = mat3(&XYZ_TO_LINEAR_SRGB).inverse();
        let point = bruneton_earth_at(CHANNEL_WAVELENGTHS_NM);
        for (name, atm, m) in
            [("point samples shown as sRGB primaries (before)", &point, srgb), ("bands, fitted matrix", &bands, fit)]
        {
            let samples = colour_samples(atm, &bruneton_earth_at, &suns, 300);
            for sun in suns {
                let of_sun: Vec<&ColourSample> =
                    samples.iter().filter(|s| s.label.contains(&format!("sun {sun}°"))).collect();
                let sky = of_sun
                    .iter()
                    .filter(|s| s.label.starts_with("sky"))
                    .map(|s| (uv(m * s.channels) - uv(s.xyz)).length() * 1e3)
                    .fold(0.0, f64::max);
                let ground = of_sun
                    .iter()
                    .filter(|s| !s.label.starts_with("sky"))
                    .map(|s| (uv(m * s.channels) - uv(s.xyz)).length() * 1e3)
                    .fold(0.0, f64::max);
                let y = of_sun
                    .iter()
                    .map(|s| (m * s.channels).y / s.xyz.y)
                    .fold((f64::MAX, f64::MIN), |a, r| (a.0.min(r), a.1.max(r)));
                println!(
                    "{name}: sun {sun:5.1}: worst u'v' x1e3 sky {sky:5.1} ground {ground:5.1}; Y ratio {:.3}..{:.3}",
                    y.0, y.1
                );
            }
            for s in samples.iter().filter(|s| s.label.starts_with("sun")) {
                println!("  {}: u'v' x1e3 {:.1}", s.label, (uv(m * s.channels) - uv(s.xyz)).length() * 1e3);
            }
            let (w, label) = worst_uv(&samples, m);
            println!("{name}: worst {:.1} at {label}", w * 1e3);
        }
    }
}

//! Twins of shaders/common/tonemap.wgsl: the tone curve, and the photometry
//! and metering of exposure.

use super::spectral::{CHANNELS_TO_XYZ, SOLAR_IRRADIANCE_BANDS, XYZ_TO_LINEAR_SRGB};
use crate::params::{Exposure, Tonemap};

/// Luminance per unit radiance in each channel: 683 lm W^-1 times the Y
/// row of reference::spectral::CHANNELS_TO_XYZ (the channels are spectral
/// bands; see that module). With the default solar irradiance they give
/// 133 klx at the top of the atmosphere (the measured solar illuminance is
/// 128 to 133 klx). units: cd m^-2 per W m^-2 sr^-1 nm^-1, that is lm W^-1 nm
pub const LUMINOUS_EFFICACY_RGB: [f64; 3] =
    [683.0 * CHANNELS_TO_XYZ[1][0], 683.0 * CHANNELS_TO_XYZ[1][1], 683.0 * CHANNELS_TO_XYZ[1][2]];

/// Luminance per unit radiance in all three channels (their sum). units: lm W^-1 nm
pub const LUMINANCE_PER_RADIANCE: f64 = LUMINOUS_EFFICACY_RGB[0] + LUMINOUS_EFFICACY_RGB[1] + LUMINOUS_EFFICACY_RGB[2];

/// Linear sRGB of the channels' radiance: XYZ_TO_LINEAR_SRGB times
/// CHANNELS_TO_XYZ, white-balanced to the sun above the atmosphere (a
/// diagonal scale of the sRGB channels that shows the default solar
/// irradiance as neutral, as a camera set to daylight would, and as
/// Bruneton 2017's demo does), and scaled so that equal radiance in the
/// three channels has luminance 1 before the balance. The display
/// transform applies it before the exposure, so an exposure e shows
/// luminance L at about e L / LUMINANCE_PER_RADIANCE. Rows R, G, B. units: 1
pub const CHANNELS_TO_LINEAR_SRGB: [[f64; 3]; 3] = channels_to_linear_srgb();

const fn channels_to_linear_srgb() -> [[f64; 3]; 3] {
    let y = CHANNELS_TO_XYZ[1][0] + CHANNELS_TO_XYZ[1][1] + CHANNELS_TO_XYZ[1][2];
    let mut m = [[0.0; 3]; 3];
    let mut row = 0;
    while row < 3 {
        let mut col = 0;
        while col < 3 {
            let mut k = 0;
            while k < 3 {
                m[row][col] += XYZ_TO_LINEAR_SRGB[row][k] * CHANNELS_TO_XYZ[k][col] / y;
                k += 1;
            }
            col += 1;
        }
        row += 1;
    }
    // The sun's sRGB colour, and its luminance.
    let mut white = [0.0; 3];
    let mut row = 0;
    while row < 3 {
        let mut col = 0;
        while col < 3 {
            white[row] += m[row][col] * SOLAR_IRRADIANCE_BANDS[col];
            col += 1;
        }
        row += 1;
    }
    let luminance = 0.2126 * white[0] + 0.7152 * white[1] + 0.0722 * white[2];
    let mut row = 0;
    while row < 3 {
        let mut col = 0;
        while col < 3 {
            m[row][col] *= luminance / white[row];
            col += 1;
        }
        row += 1;
    }
    m
}

/// The saturating luminance of a camera at ISO 100 is this times 2^EV100
/// (78 / (S q) with S = 100 and lens transmission q = 0.65). units: cd m^-2
pub const SATURATION_LUMINANCE_FACTOR: f64 = 1.2;

/// Reflected-light meter calibration K (ISO 2720). units: cd s m^-2
pub const METER_CALIBRATION_K: f64 = 12.5;

/// Luminance below which a pixel meters as this (black pixels would make
/// the log-average zero), a moonless night sky's. units: cd m^-2
pub const LUMINANCE_FLOOR: f64 = 1.0e-4;

pub fn tonemap_aces(x: f64) -> f64 {
    let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
    ((x * (a * x + b)) / (x * (c * x + d) + e)).clamp(0.0, 1.0)
}

pub fn linear_to_srgb(x: f64) -> f64 {
    if x <= 0.0031308 {
        x * 12.92
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Twin: WGSL channels_to_linear_srgb.
pub fn channels_to_linear_srgb_of(radiance: [f64; 3]) -> [f64; 3] {
    CHANNELS_TO_LINEAR_SRGB.map(|row| row[0] * radiance[0] + row[1] * radiance[1] + row[2] * radiance[2])
}

/// Twin: WGSL display_encode.
pub fn display_encode(radiance: [f64; 3], exposure: f64, tonemap: Tonemap) -> [f64; 3] {
    channels_to_linear_srgb_of(radiance).map(|c| {
        let x = (c * exposure).max(0.0);
        let mapped = match tonemap {
            Tonemap::Aces => tonemap_aces(x),
            Tonemap::Clamp => x.clamp(0.0, 1.0),
        };
        linear_to_srgb(mapped)
    })
}

/// Twin: WGSL photometric_luminance. units: cd m^-2
pub fn photometric_luminance(radiance: [f64; 3]) -> f64 {
    radiance.iter().zip(LUMINOUS_EFFICACY_RGB).map(|(c, w)| c.max(0.0) * w).sum()
}

/// Twin: WGSL exposure_from_ev100. units: sr nm m^2 W^-1
pub fn exposure_from_ev100(ev100: f64) -> f64 {
    LUMINANCE_PER_RADIANCE / (SATURATION_LUMINANCE_FACTOR * ev100.exp2())
}

/// Inverse of exposure_from_ev100. Twin: WGSL ev100_from_exposure. units: EV
pub fn ev100_from_exposure(exposure: f64) -> f64 {
    (LUMINANCE_PER_RADIANCE / (SATURATION_LUMINANCE_FACTOR * exposure)).log2()
}

/// Twin: WGSL metered_ev100. units: EV
pub fn metered_ev100(l_avg: f64, compensation_ev: f64, min_ev100: f64, max_ev100: f64) -> f64 {
    let ev = (l_avg.max(LUMINANCE_FLOOR) * 100.0 / METER_CALIBRATION_K).log2() - compensation_ev;
    ev.clamp(min_ev100, max_ev100)
}

/// Log-average luminance of an image, exp(mean ln max(L, floor)): the twin
/// of the composite's per-workgroup sums and the exposure pass's total.
/// units: cd m^-2
pub fn log_average_luminance(pixels: impl Iterator<Item = [f64; 3]>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for p in pixels {
        sum += photometric_luminance(p).max(LUMINANCE_FLOOR).ln();
        n += 1;
    }
    (sum / n.max(1) as f64).exp()
}

/// The exposure that a frame of log-average luminance `l_avg` gets, and
/// the EV100 it corresponds to. Twin: composite/exposure.wgsl.
pub fn resolve_exposure(mode: Exposure, l_avg: f64) -> ExposureReading {
    let (exposure, ev100) = match mode {
        Exposure::Fixed(k) => (k, ev100_from_exposure(k)),
        Exposure::Ev100(ev) => (exposure_from_ev100(ev), ev),
        Exposure::Auto { compensation_ev, min_ev100, max_ev100 } => {
            let ev = metered_ev100(l_avg, compensation_ev, min_ev100, max_ev100);
            (exposure_from_ev100(ev), ev)
        }
    };
    ExposureReading { exposure, ev100, log_average_luminance: l_avg }
}

/// The exposure a frame was shown at.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ExposureReading {
    /// The factor on radiance. units: sr nm m^2 W^-1
    pub exposure: f64,
    /// The camera's EV100 that gives it. units: EV
    pub ev100: f64,
    /// The frame's log-average luminance. units: cd m^-2
    pub log_average_luminance: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sun above the atmosphere has the illuminance measured, 128 to
    /// 133 klx, and displays neutral with the luminance that the exposure
    /// assumes (its photometric luminance over LUMINANCE_PER_RADIANCE).
    #[test]
    fn the_sun_has_its_illuminance_and_displays_white() {
        let e = crate::params::Atmosphere::default().solar_irradiance;
        let lux = photometric_luminance(e);
        assert!((128e3..134e3).contains(&lux), "{lux} lx");
        let shown = channels_to_linear_srgb_of(e);
        let y = lux / LUMINANCE_PER_RADIANCE;
        // Neutral to rounding; the luminance to 1e-4, the rounding of sRGB's
        // luminance weights against XYZ_TO_LINEAR_SRGB's inverse.
        assert!(shown.iter().all(|c| (c / shown[0] - 1.0).abs() < 1e-12), "{shown:?}");
        assert!((shown[0] / y - 1.0).abs() < 1e-4, "{shown:?} for luminance {y}");
    }

    /// A uniform grey frame meters to log2(L S / K); an 18 % grey card in
    /// sunlight of 100 klx (L = 0.18 * 1e5 / pi cd m^-2) reads about EV100
    /// 15.5, the sunny-16 rule's 15; ev100 and the exposure factor invert.
    #[test]
    fn metering_follows_the_reflected_light_meter_equation() {
        let card = 0.18 * 1.0e5 / std::f64::consts::PI;
        let ev = metered_ev100(card, 0.0, -10.0, 25.0);
        assert!((ev - (card * 8.0).log2()).abs() < 1e-12);
        assert!((15.0..16.0).contains(&ev), "{ev}");
        assert_eq!(metered_ev100(card, 1.0, -10.0, 25.0), ev - 1.0);
        assert_eq!(metered_ev100(1e-9, 0.0, 0.0, 18.0), 0.0);
        assert_eq!(metered_ev100(1e12, 0.0, 0.0, 18.0), 18.0);
        // The metered frame's average maps to 1 / (1.2 * 8) of saturation.
        let grey = [card / LUMINANCE_PER_RADIANCE; 3];
        let x = photometric_luminance(grey) / LUMINANCE_PER_RADIANCE * exposure_from_ev100(ev);
        assert!((x - 1.0 / 9.6).abs() < 1e-9, "{x}");
        let fixed = resolve_exposure(Exposure::Fixed(12.0), card);
        assert!((exposure_from_ev100(fixed.ev100) - 12.0).abs() < 1e-9);
    }

    #[test]
    fn log_average_is_the_geometric_mean_with_a_floor() {
        let grey = |l: f64| [l / LUMINANCE_PER_RADIANCE; 3];
        let avg = log_average_luminance([grey(10.0), grey(1000.0)].into_iter());
        assert!((avg - 100.0).abs() < 1e-9, "{avg}");
        let dark = log_average_luminance([grey(0.0), grey(1.0)].into_iter());
        assert!((dark - LUMINANCE_FLOOR.sqrt()).abs() < 1e-12, "{dark}");
    }
}

//! Image comparison: NVIDIA FLIP (mean and 99th percentile), PSNR, maximum
//! absolute difference, and non-finite pixel counts.

/// The fixed exposure at which methods' display images are compared (FLIP
/// in sweeps, benchmarks and tests, and `compare` on EXR files): the
/// default before auto exposure, so that an exposure difference between two
/// methods' frames never counts as error, and every bound measured before
/// still holds. units: sr nm m^2 W^-1
pub const COMPARISON_EXPOSURE: f64 = 12.0;

use super::image_io::LoadedImage;
use crate::error::{Error, Result};
use crate::params::Tonemap;
use crate::reference::tonemap::display_encode;

#[derive(Debug, Clone, serde::Serialize)]
pub struct Metrics {
    pub width: u32,
    pub height: u32,
    pub flip_mean: f64,
    pub flip_p99: f64,
    /// Over display-encoded values in [0, 1].
    pub psnr_db: f64,
    /// Over the stored values (linear radiance for EXR).
    pub max_abs_diff: f64,
    pub nan_inf_pixels: usize,
    pub nan_inf_pixels_a: usize,
    pub nan_inf_pixels_b: usize,
}

/// Display-encoded 8-bit RGB for FLIP. EXR radiance goes through the same
/// exposure and ACES curve as `volsky render`; PNG values are already display values.
fn display_bytes(img: &LoadedImage, exposure: f64) -> Vec<u8> {
    img.values
        .iter()
        .flat_map(|p| {
            let d = if img.is_hdr {
                let v = p.map(|c| if c.is_finite() { c as f64 } else { 0.0 });
                display_encode(v, exposure, Tonemap::Aces).map(|c| c as f32)
            } else {
                *p
            };
            d.map(|c| (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
        })
        .collect()
}

fn non_finite(img: &LoadedImage) -> usize {
    img.values.iter().filter(|p| p.iter().any(|c| !c.is_finite())).count()
}

/// FLIP error map (values in [0, 1]) of `test` against `reference`, both
/// display-encoded RGB8, row-major.
pub fn flip_map(width: u32, height: u32, reference: &[u8], test: &[u8]) -> Vec<f32> {
    let r = nv_flip::FlipImageRgb8::with_data(width, height, reference);
    let t = nv_flip::FlipImageRgb8::with_data(width, height, test);
    nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec()
}

/// (mean, 99th percentile) of a FLIP map.
pub fn flip_stats(map: &[f32]) -> (f64, f64) {
    let mean = map.iter().map(|&v| v as f64).sum::<f64>() / map.len() as f64;
    let mut sorted = map.to_vec();
    sorted.sort_by(f32::total_cmp);
    let idx = ((sorted.len() as f64 * 0.99).ceil() as usize).clamp(1, sorted.len()) - 1;
    (mean, sorted[idx] as f64)
}

/// FLIP error map in NVIDIA's magma colours, RGB8 row-major.
pub fn flip_map_magma(width: u32, height: u32, map: &[f32]) -> Vec<u8> {
    let image = nv_flip::FlipImageFloat::with_data(width, height, map);
    image.apply_color_lut(&nv_flip::magma_lut()).to_vec()
}

/// Compares `b` (test) against `a` (reference). `exposure` applies to EXR
/// inputs. Returns the metrics and the FLIP map.
pub fn compare_with_map(a: &LoadedImage, b: &LoadedImage, exposure: f64) -> Result<(Metrics, Vec<f32>)> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Input {
            path: "second image".into(),
            message: format!("size {}x{} differs from the first image's {}x{}", b.width, b.height, a.width, a.height),
        });
    }
    let (da, db) = (display_bytes(a, exposure), display_bytes(b, exposure));
    let map = flip_map(a.width, a.height, &da, &db);
    let (flip_mean, flip_p99) = flip_stats(&map);
    let mse = da.iter().zip(&db).map(|(&x, &y)| ((x as f64 - y as f64) / 255.0).powi(2)).sum::<f64>() / da.len() as f64;
    let psnr_db = if mse > 0.0 { 10.0 * (1.0 / mse).log10() } else { f64::INFINITY };
    let max_abs_diff = a
        .values
        .iter()
        .zip(&b.values)
        .flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| (*x as f64 - *y as f64).abs()))
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max);
    let (na, nb) = (non_finite(a), non_finite(b));
    let metrics = Metrics {
        width: a.width,
        height: a.height,
        flip_mean,
        flip_p99,
        psnr_db,
        max_abs_diff,
        nan_inf_pixels: na + nb,
        nan_inf_pixels_a: na,
        nan_inf_pixels_b: nb,
    };
    Ok((metrics, map))
}

/// Compares `b` (test) against `a` (reference). `exposure` applies to EXR inputs.
pub fn compare(a: &LoadedImage, b: &LoadedImage, exposure: f64) -> Result<Metrics> {
    compare_with_map(a, b, exposure).map(|(m, _)| m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(values: Vec<[f32; 3]>, w: u32, h: u32, is_hdr: bool) -> LoadedImage {
        LoadedImage { width: w, height: h, values, is_hdr }
    }

    #[test]
    fn identical_images_have_zero_error() {
        let v: Vec<[f32; 3]> = (0..64 * 32).map(|i| [(i % 64) as f32 / 64.0, 0.5, 0.25]).collect();
        let m = compare(&img(v.clone(), 64, 32, false), &img(v, 64, 32, false), 1.0).unwrap();
        assert_eq!(m.flip_mean, 0.0);
        assert!(m.psnr_db.is_infinite());
        assert_eq!(m.max_abs_diff, 0.0);
    }

    #[test]
    fn different_images_have_error_and_nans_are_counted() {
        let a: Vec<[f32; 3]> = vec![[0.2, 0.2, 0.2]; 64 * 32];
        let mut b = a.clone();
        for p in b.iter_mut().take(64 * 16) {
            *p = [0.9, 0.1, 0.1];
        }
        b[5] = [f32::NAN, 0.0, 0.0];
        let m = compare(&img(a, 64, 32, true), &img(b, 64, 32, true), 1.0).unwrap();
        assert!(m.flip_mean > 0.05, "{m:?}");
        assert!(m.flip_p99 >= m.flip_mean);
        assert!(m.psnr_db < 30.0);
        assert!((m.max_abs_diff - 0.7).abs() < 1e-6);
        assert_eq!((m.nan_inf_pixels_a, m.nan_inf_pixels_b, m.nan_inf_pixels), (0, 1, 1));
    }

    #[test]
    fn size_mismatch_is_an_input_error() {
        let e = compare(&img(vec![[0.0; 3]; 4], 2, 2, false), &img(vec![[0.0; 3]; 6], 3, 2, false), 1.0).unwrap_err();
        assert!(e.is_user_input());
    }
}

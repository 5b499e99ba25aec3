//! Image files: sRGB PNG for display, linear EXR for radiance.

use crate::error::{Error, Result};
use std::path::Path;

fn out_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output { path: path.display().to_string(), message: e.to_string() }
}

fn ensure_parent(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| out_err(path, e))?;
    }
    Ok(())
}

/// Writes row-major sRGB RGBA8 pixels as a PNG.
pub fn write_png(path: &Path, width: u32, height: u32, rgba8: &[u8]) -> Result<()> {
    ensure_parent(path)?;
    image::save_buffer(path, rgba8, width, height, image::ColorType::Rgba8).map_err(|e| out_err(path, e))
}

/// Writes row-major linear RGBA f32 radiance as an OpenEXR file (RGB).
pub fn write_exr(path: &Path, width: u32, height: u32, rgba: &[f32]) -> Result<()> {
    ensure_parent(path)?;
    let rgb: Vec<f32> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    let img = image::Rgb32FImage::from_raw(width, height, rgb).ok_or_else(|| out_err(path, "pixel count mismatch"))?;
    img.save_with_format(path, image::ImageFormat::OpenExr).map_err(|e| out_err(path, e))
}

pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// An image read for comparison, RGB, row-major.
pub struct LoadedImage {
    pub width: u32,
    pub height: u32,
    /// Stored values: linear radiance for EXR, 0..1 sRGB-encoded for PNG.
    pub values: Vec<[f32; 3]>,
    pub is_hdr: bool,
}

pub fn load_image(path: &Path) -> Result<LoadedImage> {
    let err = |m: String| Error::Input { path: path.display().to_string(), message: m };
    let img = image::ImageReader::open(path)
        .map_err(|e| err(e.to_string()))?
        .with_guessed_format()
        .map_err(|e| err(e.to_string()))?
        .decode()
        .map_err(|e| err(format!("not a readable PNG or EXR image: {e}")))?;
    let is_hdr = matches!(img.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
    let (width, height) = (img.width(), img.height());
    let values = if is_hdr {
        img.to_rgb32f().pixels().map(|p| p.0).collect()
    } else {
        img.to_rgb8().pixels().map(|p| p.0.map(|c| c as f32 / 255.0)).collect()
    };
    Ok(LoadedImage { width, height, values, is_hdr })
}

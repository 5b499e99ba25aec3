//! GPU resources that several stages share, below them all: the volumetric targets (L, T) that the far level or
//! brute force fills and the composite reads, the composite's output
//! targets that the far level's debug views paint over, and the group-0
//! uniforms (`uniforms`).

pub mod media;
pub mod uniforms;

use crate::gpu::{texture_2d, workgroups, Context, Readback};
use crate::reference::tonemap::ExposureReading;
use bytemuck::{Pod, Zeroable};

/// In-scattered radiance L and transmittance T per pixel.
pub struct VolumeTargets {
    pub width: u32,
    pub height: u32,
    pub inscatter_view: wgpu::TextureView,
    pub transmittance_view: wgpu::TextureView,
}

impl VolumeTargets {
    pub fn new(ctx: &Context, width: u32, height: u32) -> Self {
        let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING;
        let make = |label: &str| {
            texture_2d(ctx, label, (width, height), wgpu::TextureFormat::Rgba32Float, usage)
                .create_view(&Default::default())
        };
        Self { width, height, inscatter_view: make("inscatter"), transmittance_view: make("transmittance") }
    }
}

/// Twin: WGSL `ExposureResult`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuExposure {
    /// units: sr nm m^2 W^-1
    pub exposure: f32,
    /// units: EV
    pub ev100: f32,
    /// units: cd m^-2
    pub log_average_luminance: f32,
    pub _pad0: f32,
}

impl From<GpuExposure> for ExposureReading {
    fn from(e: GpuExposure) -> Self {
        Self {
            exposure: e.exposure as f64,
            ev100: e.ev100 as f64,
            log_average_luminance: e.log_average_luminance as f64,
        }
    }
}

pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
pub const LDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The composite's outputs: linear radiance, the display image and the
/// exposure between them.
pub struct OutputTargets {
    pub hdr: wgpu::Texture,
    pub hdr_view: wgpu::TextureView,
    pub ldr: wgpu::Texture,
    pub ldr_view: wgpu::TextureView,
    /// Sum of ln luminance (cd m^-2) over each composite workgroup's pixels.
    pub log_luminance_sums: wgpu::Buffer,
    /// One `GpuExposure`.
    pub exposure: wgpu::Buffer,
    pub exposure_readback: Readback,
}

impl OutputTargets {
    pub fn new(ctx: &Context, width: u32, height: u32) -> Self {
        // Texture binding: the far level's debug views read the HDR image.
        let usage =
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::TEXTURE_BINDING;
        let make = |label: &str, format| texture_2d(ctx, label, (width, height), format, usage);
        let hdr = make("hdr", HDR_FORMAT);
        let ldr = make("ldr", LDR_FORMAT);
        let (gx, gy) = workgroups(width, height);
        let buffer = |label: &str, size: u64| {
            ctx.create_buffer(label, size, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC)
        };
        let exposure_size = std::mem::size_of::<GpuExposure>() as u64;
        Self {
            hdr_view: hdr.create_view(&Default::default()),
            ldr_view: ldr.create_view(&Default::default()),
            hdr,
            ldr,
            log_luminance_sums: buffer("log_luminance_sums", (gx * gy) as u64 * 4),
            exposure: buffer("exposure", exposure_size),
            exposure_readback: Readback::new_buffer(ctx, "exposure readback", exposure_size),
        }
    }

    /// The exposure of the last frame encoded (after its submission).
    pub fn read_exposure(&self, ctx: &Context) -> crate::error::Result<ExposureReading> {
        let bytes = ctx.read_buffer(&self.exposure_readback.buffer)?;
        Ok((*bytemuck::from_bytes::<GpuExposure>(&bytes)).into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders::assert_layout;
    use std::mem::{offset_of, size_of};

    #[test]
    fn gpu_exposure_matches_wgsl() {
        let rust = &[
            ("exposure", offset_of!(GpuExposure, exposure)),
            ("ev100", offset_of!(GpuExposure, ev100)),
            ("log_average_luminance", offset_of!(GpuExposure, log_average_luminance)),
            ("_pad0", offset_of!(GpuExposure, _pad0)),
        ];
        assert_layout("exposure", "ExposureResult", rust, size_of::<GpuExposure>());
    }
}

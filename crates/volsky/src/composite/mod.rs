//! Composite: out = scene * T + L and the sun disk (composite.wgsl), the
//! frame's exposure, metered from its log-average luminance or fixed
//! (exposure.wgsl), then the tone curve and sRGB (tonemap.wgsl). Also the
//! image files (PNG, EXR) and image metrics (FLIP, PSNR).

pub mod image_io;
pub mod metrics;

use crate::frame::{FrameBindings, VolumeTargets};
use crate::gpu::{texture_2d, workgroups, Context, FramePipeline, Readback};
use crate::reference::tonemap::ExposureReading;
use crate::scene::SceneTargets;
use bytemuck::{Pod, Zeroable};

/// Threads of the exposure pass's single workgroup.
pub const EXPOSURE_WORKGROUP_SIZE: u32 = 256;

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
        let make = |label: &str, format| texture_2d(&ctx.device, label, (width, height), format, usage);
        let hdr = make("hdr", HDR_FORMAT);
        let ldr = make("ldr", LDR_FORMAT);
        let (gx, gy) = workgroups(width, height);
        let buffer = |label: &str, size: u64| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let exposure_size = std::mem::size_of::<GpuExposure>() as u64;
        Self {
            hdr_view: hdr.create_view(&Default::default()),
            ldr_view: ldr.create_view(&Default::default()),
            hdr,
            ldr,
            log_luminance_sums: buffer("log_luminance_sums", (gx * gy) as u64 * 4),
            exposure: buffer("exposure", exposure_size),
            exposure_readback: Readback::new_buffer(&ctx.device, "exposure readback", exposure_size),
        }
    }

    /// The exposure of the last frame encoded (after its submission).
    pub fn read_exposure(&self, ctx: &Context) -> crate::error::Result<ExposureReading> {
        let bytes = ctx.read_buffer(&self.exposure_readback.buffer)?;
        Ok((*bytemuck::from_bytes::<GpuExposure>(&bytes)).into())
    }
}

/// The composite, exposure and tone-map passes.
pub struct Composite {
    pipeline: FramePipeline,
    exposure: FramePipeline,
    tonemap: FramePipeline,
}

impl Composite {
    pub fn new(ctx: &Context) -> Self {
        Self {
            pipeline: FramePipeline::new(&ctx.device, "composite"),
            exposure: FramePipeline::new(&ctx.device, "exposure"),
            tonemap: FramePipeline::new(&ctx.device, "tonemap"),
        }
    }

    /// Encodes the three passes; `timer` opens each one's timestamps.
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        scene: &SceneTargets,
        volume: &VolumeTargets,
        output: &OutputTargets,
        timer: &mut crate::gpu::Timer,
    ) {
        let tv = wgpu::BindingResource::TextureView;
        let (x, y) = workgroups(volume.width, volume.height);
        let run = |encoder: &mut wgpu::CommandEncoder,
                   timer: &mut crate::gpu::Timer,
                   label: &'static str,
                   pipeline: &FramePipeline,
                   entries: &[(u32, wgpu::BindingResource<'_>)],
                   (gx, gy): (u32, u32)| {
            let layout = |i| pipeline.pipeline.get_bind_group_layout(i);
            let frame_group = frame_bindings.group(ctx, label, &layout(0), &pipeline.group0);
            let group = crate::gpu::bind_group(&ctx.device, label, &layout(1), entries);
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: timer.compute(label),
            });
            pass.set_pipeline(&pipeline.pipeline);
            pass.set_bind_group(0, &frame_group, &[]);
            pass.set_bind_group(1, &group, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        };
        let sums = || output.log_luminance_sums.as_entire_binding();
        let exposure = || output.exposure.as_entire_binding();
        run(
            encoder,
            timer,
            "composite",
            &self.pipeline,
            &[
                (0, tv(&scene.color_view)),
                (1, tv(&scene.distance_view)),
                (2, tv(&volume.inscatter_view)),
                (3, tv(&volume.transmittance_view)),
                (4, tv(&output.hdr_view)),
                (5, sums()),
            ],
            (x, y),
        );
        run(encoder, timer, "exposure", &self.exposure, &[(0, sums()), (1, exposure())], (1, 1));
        run(
            encoder,
            timer,
            "tonemap",
            &self.tonemap,
            &[(0, tv(&output.hdr_view)), (1, exposure()), (2, tv(&output.ldr_view))],
            (x, y),
        );
        output.exposure_readback.copy_buffer(encoder, &output.exposure);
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

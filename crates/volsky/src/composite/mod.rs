//! Composite: out = scene * T + L, the sun disk, exposure, tone curve, sRGB.
//! Also the image files (PNG, EXR) and image metrics (FLIP, PSNR).

pub mod image_io;
pub mod metrics;

use crate::frame::{FrameBindings, VolumeTargets};
use crate::gpu::{compute_pipeline, texture_2d, workgroups, Context};
use crate::scene::SceneTargets;

pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
pub const LDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The composite's outputs: linear radiance and the display image.
pub struct OutputTargets {
    pub hdr: wgpu::Texture,
    pub hdr_view: wgpu::TextureView,
    pub ldr: wgpu::Texture,
    pub ldr_view: wgpu::TextureView,
}

impl OutputTargets {
    pub fn new(ctx: &Context, width: u32, height: u32) -> Self {
        // Texture binding: the far level's debug views read the HDR image.
        let usage =
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::TEXTURE_BINDING;
        let make = |label: &str, format| texture_2d(&ctx.device, label, (width, height), format, usage);
        let hdr = make("hdr", HDR_FORMAT);
        let ldr = make("ldr", LDR_FORMAT);
        Self {
            hdr_view: hdr.create_view(&Default::default()),
            ldr_view: ldr.create_view(&Default::default()),
            hdr,
            ldr,
        }
    }
}

pub struct Composite {
    pipeline: wgpu::ComputePipeline,
}

impl Composite {
    pub fn new(ctx: &Context) -> Self {
        Self { pipeline: compute_pipeline(&ctx.device, "composite") }
    }

    pub fn encode(
        &self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        scene: &SceneTargets,
        volume: &VolumeTargets,
        output: &OutputTargets,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let frame_group =
            frame_bindings.group(ctx, "composite frame", &self.pipeline.get_bind_group_layout(0), &[0, 1]);
        let tv = wgpu::BindingResource::TextureView;
        let group = crate::gpu::bind_group(
            &ctx.device,
            "composite",
            &self.pipeline.get_bind_group_layout(1),
            &[
                (0, tv(&scene.color_view)),
                (1, tv(&scene.distance_view)),
                (2, tv(&volume.inscatter_view)),
                (3, tv(&volume.transmittance_view)),
                (4, tv(&output.hdr_view)),
                (5, tv(&output.ldr_view)),
            ],
        );
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("composite"), timestamp_writes });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &frame_group, &[]);
        pass.set_bind_group(1, &group, &[]);
        let (x, y) = workgroups(volume.width, volume.height);
        pass.dispatch_workgroups(x, y, 1);
    }
}

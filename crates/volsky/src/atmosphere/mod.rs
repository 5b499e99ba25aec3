//! The physical atmosphere on the GPU: the optical depth table (Tan et al.
//! 2020 eq. 3). The model's functions live in shaders/common/atmosphere.wgsl
//! with their f64 twins in reference::atmosphere.

use crate::gpu::{bind_group, compute_pipeline, texture_2d, workgroups, Context};
use crate::params::gpu::GpuAtmosphere;

/// Texels along x_mu (the view direction) of the optical depth table.
pub const OPTICAL_DEPTH_LUT_WIDTH: u32 = 512;
/// Texels along x_r (the altitude) of the optical depth table.
pub const OPTICAL_DEPTH_LUT_HEIGHT: u32 = 128;
/// Trapezoidal intervals per texel when the table is built.
pub const OPTICAL_DEPTH_LUT_STEPS: u32 = 500;
pub const OPTICAL_DEPTH_LUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// The table T[h, cos phi]: per texel, the Rayleigh, Mie and ozone column
/// densities (m) from (r, mu) to the top of the atmosphere. It is rebuilt
/// only when the atmosphere changes.
pub struct OpticalDepthLut {
    pipeline: wgpu::ComputePipeline,
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

impl OpticalDepthLut {
    pub fn new(ctx: &Context) -> Self {
        let texture = texture_2d(
            &ctx.device,
            "optical_depth_lut",
            (OPTICAL_DEPTH_LUT_WIDTH, OPTICAL_DEPTH_LUT_HEIGHT),
            OPTICAL_DEPTH_LUT_FORMAT,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        let view = texture.create_view(&Default::default());
        Self { pipeline: compute_pipeline(&ctx.device, "optical_depth_lut"), texture, view }
    }

    /// Records the pass that fills the table for `atmosphere`.
    pub fn encode(
        &self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        atmosphere: &wgpu::Buffer,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let group = bind_group(
            &ctx.device,
            "optical_depth_lut",
            &self.pipeline.get_bind_group_layout(0),
            &[(0, atmosphere.as_entire_binding()), (1, wgpu::BindingResource::TextureView(&self.view))],
        );
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("optical_depth_lut"), timestamp_writes });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &group, &[]);
        let (x, y) = workgroups(OPTICAL_DEPTH_LUT_WIDTH, OPTICAL_DEPTH_LUT_HEIGHT);
        pass.dispatch_workgroups(x, y, 1);
    }

    /// Builds the table for `atmosphere` and returns it as row-major
    /// [column_R, column_M, column_O, 0] texels (for tests and the CPU twin).
    pub fn build_and_read(&self, ctx: &Context, atmosphere: &GpuAtmosphere) -> crate::Result<Vec<[f32; 4]>> {
        let buffer = ctx.uniform_buffer("atmosphere", atmosphere);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        self.encode(ctx, &mut encoder, &buffer, None);
        let readback = crate::gpu::Readback::new(
            &ctx.device,
            "optical_depth_lut readback",
            OPTICAL_DEPTH_LUT_WIDTH,
            OPTICAL_DEPTH_LUT_HEIGHT,
            16,
        );
        readback.copy_from(&mut encoder, &self.texture, wgpu::TextureAspect::All);
        ctx.queue.submit([encoder.finish()]);
        let bytes = readback.read(ctx)?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }
}

//! The physical atmosphere on the GPU: the optical depth table (Tan et al.
//! 2020 eq. 3), the multiple-scattering table (Hillaire 2020) and the sky
//! irradiance table. The model's functions live in
//! shaders/common/atmosphere.wgsl and multiple_scattering.wgsl with their f64
//! twins in reference::atmosphere and reference::multiple_scattering.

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

/// Texels along mu_s (cos of the sun's zenith) of the multiple-scattering table.
pub const MULTIPLE_SCATTERING_LUT_WIDTH: u32 = 64;
/// Texels along the altitude of the multiple-scattering table.
pub const MULTIPLE_SCATTERING_LUT_HEIGHT: u32 = 32;
/// rgba tiles per multiple-scattering texel, side by side along x in its
/// texture (reference::multiple_scattering::MultipleScatteringTexel).
pub const MULTIPLE_SCATTERING_LUT_TILES: u32 = 3;
/// Rings of equal solid angle (and azimuths per ring) over which each
/// multiple-scattering texel integrates.
pub const MULTIPLE_SCATTERING_RINGS: u32 = 16;
/// Midpoint steps along each of those rays (Hillaire 2020 uses 20).
pub const MULTIPLE_SCATTERING_STEPS: u32 = 20;
/// Texels along mu_s of the sky irradiance table (Bruneton 2017's 64 x 16).
pub const SKY_IRRADIANCE_LUT_WIDTH: u32 = 64;
/// Texels along the altitude of the sky irradiance table.
pub const SKY_IRRADIANCE_LUT_HEIGHT: u32 = 16;
/// Rings (and azimuths per ring) of the upper hemisphere per irradiance texel.
pub const SKY_IRRADIANCE_RINGS: u32 = 8;
/// Midpoint steps along each sky ray of the irradiance table.
pub const SKY_IRRADIANCE_STEPS: u32 = 24;

/// Texels read back from a table: [r, g, b, a] each, row-major.
pub type Texels = Vec<[f32; 4]>;

/// The multiple-scattering table (Hillaire 2020's, with the second order's
/// Rayleigh anisotropy) and the sky irradiance table built from it, over
/// (mu_s, r): the first per unit solar irradiance, the second in W m^-2 nm^-1
/// (shaders/common/multiple_scattering.wgsl). Rebuilt with the optical
/// depth table, only when the atmosphere changes.
pub struct SkyLuts {
    multiple_scattering_pipeline: wgpu::ComputePipeline,
    sky_irradiance_pipeline: wgpu::ComputePipeline,
    pub multiple_scattering: wgpu::Texture,
    pub multiple_scattering_view: wgpu::TextureView,
    pub sky_irradiance: wgpu::Texture,
    pub sky_irradiance_view: wgpu::TextureView,
}

impl SkyLuts {
    pub fn new(ctx: &Context) -> Self {
        let usage =
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC;
        let multiple_scattering = texture_2d(
            &ctx.device,
            "multiple_scattering_lut",
            (MULTIPLE_SCATTERING_LUT_WIDTH * MULTIPLE_SCATTERING_LUT_TILES, MULTIPLE_SCATTERING_LUT_HEIGHT),
            OPTICAL_DEPTH_LUT_FORMAT,
            usage,
        );
        let sky_irradiance = texture_2d(
            &ctx.device,
            "sky_irradiance_lut",
            (SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_LUT_HEIGHT),
            OPTICAL_DEPTH_LUT_FORMAT,
            usage,
        );
        Self {
            multiple_scattering_pipeline: compute_pipeline(&ctx.device, "multiple_scattering_lut"),
            sky_irradiance_pipeline: compute_pipeline(&ctx.device, "sky_irradiance_lut"),
            multiple_scattering_view: multiple_scattering.create_view(&Default::default()),
            sky_irradiance_view: sky_irradiance.create_view(&Default::default()),
            multiple_scattering,
            sky_irradiance,
        }
    }

    /// Records both passes for `atmosphere`, after the optical depth
    /// table's, timed by `timer` where there is one.
    pub fn encode(
        &self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        atmosphere: &wgpu::Buffer,
        optical_depth: &wgpu::TextureView,
        mut timer: Option<&mut crate::gpu::Timer>,
    ) {
        let tv = wgpu::BindingResource::TextureView;
        let mut pass = |label: &'static str,
                        pipeline: &wgpu::ComputePipeline,
                        entries: &[(u32, wgpu::BindingResource<'_>)],
                        (w, h)| {
            let group = bind_group(&ctx.device, label, &pipeline.get_bind_group_layout(0), entries);
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: timer.as_mut().and_then(|t| t.compute(label)),
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &group, &[]);
            let (x, y) = workgroups(w, h);
            pass.dispatch_workgroups(x, y, 1);
        };
        pass(
            "multiple_scattering_lut",
            &self.multiple_scattering_pipeline,
            &[(0, atmosphere.as_entire_binding()), (1, tv(optical_depth)), (2, tv(&self.multiple_scattering_view))],
            (MULTIPLE_SCATTERING_LUT_WIDTH, MULTIPLE_SCATTERING_LUT_HEIGHT),
        );
        pass(
            "sky_irradiance_lut",
            &self.sky_irradiance_pipeline,
            &[
                (0, atmosphere.as_entire_binding()),
                (1, tv(optical_depth)),
                (2, tv(&self.multiple_scattering_view)),
                (3, tv(&self.sky_irradiance_view)),
            ],
            (SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_LUT_HEIGHT),
        );
    }

    /// Both tables as built last, row-major rgba texels: (multiple
    /// scattering, its MULTIPLE_SCATTERING_LUT_TILES tiles side by side;
    /// sky irradiance, [r, g, b, 0]), for tests and the CPU twin.
    pub fn read(&self, ctx: &Context) -> crate::Result<(Texels, Texels)> {
        let read = |texture: &wgpu::Texture, label: &str, w: u32, h: u32| -> crate::Result<Texels> {
            let readback = crate::gpu::Readback::new(&ctx.device, label, w, h, 16);
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            readback.copy_from(&mut encoder, texture, wgpu::TextureAspect::All);
            ctx.queue.submit([encoder.finish()]);
            Ok(bytemuck::cast_slice(&readback.read(ctx)?).to_vec())
        };
        Ok((
            read(
                &self.multiple_scattering,
                "multiple_scattering_lut readback",
                MULTIPLE_SCATTERING_LUT_WIDTH * MULTIPLE_SCATTERING_LUT_TILES,
                MULTIPLE_SCATTERING_LUT_HEIGHT,
            )?,
            read(
                &self.sky_irradiance,
                "sky_irradiance_lut readback",
                SKY_IRRADIANCE_LUT_WIDTH,
                SKY_IRRADIANCE_LUT_HEIGHT,
            )?,
        ))
    }
}

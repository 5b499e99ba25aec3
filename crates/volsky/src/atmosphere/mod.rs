//! The physical atmosphere on the GPU: the optical depth table (Tan et al.
//! 2020 eq. 3), the multiple-scattering table (Hillaire 2020) and the sky
//! irradiance table. The model's functions live in
//! shaders/common/atmosphere.wgsl and multiple_scattering.wgsl with their f64
//! twins in reference::atmosphere and reference::multiple_scattering.

pub use crate::constants::{
    MULTIPLE_SCATTERING_LUT_HEIGHT, MULTIPLE_SCATTERING_LUT_TILES, MULTIPLE_SCATTERING_LUT_WIDTH,
    MULTIPLE_SCATTERING_RINGS, MULTIPLE_SCATTERING_STEPS, OPTICAL_DEPTH_LUT_HEIGHT, OPTICAL_DEPTH_LUT_STEPS,
    OPTICAL_DEPTH_LUT_WIDTH, SKY_IRRADIANCE_LUT_HEIGHT, SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_RINGS,
    SKY_IRRADIANCE_STEPS,
};
use crate::gpu::{bind_group, compute_pipeline, texture_2d, workgroups, Cached, Context};
use crate::resources::uniforms::GpuAtmosphere;

/// The atmosphere's tables' format (gpu::TABLE_FORMAT, as the sky view's).
pub const OPTICAL_DEPTH_LUT_FORMAT: wgpu::TextureFormat = crate::gpu::TABLE_FORMAT;

/// The table T[h, cos phi]: per texel, the Rayleigh, Mie and ozone column
/// densities (m) from (r, mu) to the top of the atmosphere. It is rebuilt
/// only when the atmosphere changes.
pub struct OpticalDepthLut {
    pipeline: wgpu::ComputePipeline,
    group: Cached<wgpu::BindGroup>,
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

impl OpticalDepthLut {
    pub fn new(ctx: &Context) -> Self {
        let texture = texture_2d(
            ctx,
            "optical_depth_lut",
            (OPTICAL_DEPTH_LUT_WIDTH, OPTICAL_DEPTH_LUT_HEIGHT),
            OPTICAL_DEPTH_LUT_FORMAT,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        let view = texture.create_view(&Default::default());
        Self { pipeline: compute_pipeline(ctx, "optical_depth_lut"), group: Cached::default(), texture, view }
    }

    /// Records the pass that fills the table for `atmosphere` (the
    /// renderer's uniform, so the bind group is kept between rebuilds).
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        atmosphere: &wgpu::Buffer,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let (pipeline, view) = (&self.pipeline, &self.view);
        // The table's own view is the struct's for its life: the key is the uniform.
        let key = [(0, atmosphere.as_entire_binding())];
        let group = self.group.get(&[&key], || Self::bind(ctx, pipeline, view, atmosphere));
        Self::record(pipeline, encoder, group, timestamp_writes);
    }

    fn bind(
        ctx: &Context,
        pipeline: &wgpu::ComputePipeline,
        view: &wgpu::TextureView,
        atmosphere: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        bind_group(
            ctx,
            "optical_depth_lut",
            &pipeline.get_bind_group_layout(0),
            &[(0, atmosphere.as_entire_binding()), (1, wgpu::BindingResource::TextureView(view))],
        )
    }

    fn record(
        pipeline: &wgpu::ComputePipeline,
        encoder: &mut wgpu::CommandEncoder,
        group: &wgpu::BindGroup,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("optical_depth_lut"), timestamp_writes });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        let (x, y) = workgroups(OPTICAL_DEPTH_LUT_WIDTH, OPTICAL_DEPTH_LUT_HEIGHT);
        pass.dispatch_workgroups(x, y, 1);
    }

    /// Builds the table for `atmosphere` and returns it as row-major
    /// [column_R, column_M, column_O, 0] texels (for tests and the CPU twin).
    pub fn build_and_read(&self, ctx: &Context, atmosphere: &GpuAtmosphere) -> crate::Result<Vec<[f32; 4]>> {
        let buffer = ctx.uniform_buffer("atmosphere", atmosphere);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        let group = Self::bind(ctx, &self.pipeline, &self.view, &buffer);
        Self::record(&self.pipeline, &mut encoder, &group, None);
        let readback = crate::gpu::Readback::new(
            ctx,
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
    /// The two passes' bind groups, kept between rebuilds.
    groups: Cached<(wgpu::BindGroup, wgpu::BindGroup)>,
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
            ctx,
            "multiple_scattering_lut",
            (MULTIPLE_SCATTERING_LUT_WIDTH * MULTIPLE_SCATTERING_LUT_TILES, MULTIPLE_SCATTERING_LUT_HEIGHT),
            OPTICAL_DEPTH_LUT_FORMAT,
            usage,
        );
        let sky_irradiance = texture_2d(
            ctx,
            "sky_irradiance_lut",
            (SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_LUT_HEIGHT),
            OPTICAL_DEPTH_LUT_FORMAT,
            usage,
        );
        Self {
            multiple_scattering_pipeline: compute_pipeline(ctx, "multiple_scattering_lut"),
            sky_irradiance_pipeline: compute_pipeline(ctx, "sky_irradiance_lut"),
            groups: Cached::default(),
            multiple_scattering_view: multiple_scattering.create_view(&Default::default()),
            sky_irradiance_view: sky_irradiance.create_view(&Default::default()),
            multiple_scattering,
            sky_irradiance,
        }
    }

    /// Records both passes for `atmosphere`, after the optical depth
    /// table's, timed by `timer` where there is one.
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        atmosphere: &wgpu::Buffer,
        optical_depth: &wgpu::TextureView,
        mut timer: Option<&mut crate::gpu::Timer>,
    ) {
        let tv = wgpu::BindingResource::TextureView;
        let (ms_pipeline, irradiance_pipeline) = (&self.multiple_scattering_pipeline, &self.sky_irradiance_pipeline);
        let (ms_view, irradiance_view) = (&self.multiple_scattering_view, &self.sky_irradiance_view);
        // The tables' own views are the struct's for its life: the key is the inputs.
        let key = [(0, atmosphere.as_entire_binding()), (1, tv(optical_depth))];
        let (ms_group, irradiance_group) = self.groups.get(&[&key], || {
            let ms = bind_group(
                ctx,
                "multiple_scattering_lut",
                &ms_pipeline.get_bind_group_layout(0),
                &[(0, atmosphere.as_entire_binding()), (1, tv(optical_depth)), (2, tv(ms_view))],
            );
            let irradiance = bind_group(
                ctx,
                "sky_irradiance_lut",
                &irradiance_pipeline.get_bind_group_layout(0),
                &[
                    (0, atmosphere.as_entire_binding()),
                    (1, tv(optical_depth)),
                    (2, tv(ms_view)),
                    (3, tv(irradiance_view)),
                ],
            );
            (ms, irradiance)
        });
        let mut pass = |label: &'static str, pipeline: &wgpu::ComputePipeline, group: &wgpu::BindGroup, (w, h)| {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: timer.as_mut().and_then(|t| t.compute(label)),
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            let (x, y) = workgroups(w, h);
            pass.dispatch_workgroups(x, y, 1);
        };
        pass(
            "multiple_scattering_lut",
            ms_pipeline,
            ms_group,
            (MULTIPLE_SCATTERING_LUT_WIDTH, MULTIPLE_SCATTERING_LUT_HEIGHT),
        );
        pass(
            "sky_irradiance_lut",
            irradiance_pipeline,
            irradiance_group,
            (SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_LUT_HEIGHT),
        );
    }

    /// Both tables as built last, row-major rgba texels: (multiple
    /// scattering, its MULTIPLE_SCATTERING_LUT_TILES tiles side by side;
    /// sky irradiance, [r, g, b, 0]), for tests and the CPU twin.
    pub fn read(&self, ctx: &Context) -> crate::Result<(Texels, Texels)> {
        let read = |texture: &wgpu::Texture, label: &str, w: u32, h: u32| -> crate::Result<Texels> {
            let readback = crate::gpu::Readback::new(ctx, label, w, h, 16);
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

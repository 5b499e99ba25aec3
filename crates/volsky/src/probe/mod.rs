//! GPU probes: tiny compute passes that evaluate shared WGSL functions at
//! given inputs, for the probe tests and `volsky probe`.

use crate::atmosphere::{OpticalDepthLut, SkyLuts};
use crate::error::Result;
use crate::gpu::{bind_group, compute_pipeline, Context};
use crate::params::gpu::{GpuAtmosphere, GpuFrame};
use crate::params::Atmosphere;
use wgpu::util::DeviceExt;

/// Floats per input of probe_functions.wgsl, in this order:
/// 0..3 layer densities (Rayleigh, Mie, ozone), 3 Rayleigh phase, 4 Mie phase,
/// 5..7 table uv, 7..9 (r, mu) back from uv, 9..12 table columns,
/// 12..15 transmittance to the sun, 15..18 transmittance to the top,
/// 18 distance to top, 19 distance to bottom, 20 ray hits ground (0/1),
/// 21..24 transmittance along the ray over half its length in the atmosphere.
pub const PROBE_OUTPUTS: usize = 24;

/// One input's row of probe_functions.wgsl, by name (PROBE_OUTPUTS floats).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbedFunctions {
    /// get_layer_densities: Rayleigh, Mie, ozone. units: 1
    pub densities: [f32; 3],
    pub rayleigh_phase: f32,
    pub mie_phase: f32,
    /// optical_depth_lut_uv_from_r_mu.
    pub lut_uv: [f32; 2],
    /// get_r_mu_from_optical_depth_lut_uv of lut_uv. units: m, 1
    pub r_mu_from_uv: [f32; 2],
    /// get_optical_depth_to_top_atmosphere_boundary: the table's columns. units: m
    pub columns: [f32; 3],
    pub transmittance_to_sun: [f32; 3],
    pub transmittance_to_top: [f32; 3],
    /// units: m
    pub distance_to_top: f32,
    /// units: m
    pub distance_to_bottom: f32,
    pub hits_ground: bool,
    /// get_transmittance_along_ray over half the ray's length in the atmosphere.
    pub transmittance_half_ray: [f32; 3],
}

impl ProbedFunctions {
    fn from_row(g: &[f32]) -> Self {
        let v3 = |i: usize| [g[i], g[i + 1], g[i + 2]];
        Self {
            densities: v3(0),
            rayleigh_phase: g[3],
            mie_phase: g[4],
            lut_uv: [g[5], g[6]],
            r_mu_from_uv: [g[7], g[8]],
            columns: v3(9),
            transmittance_to_sun: v3(12),
            transmittance_to_top: v3(15),
            distance_to_top: g[18],
            distance_to_bottom: g[19],
            hits_ground: g[20] == 1.0,
            transmittance_half_ray: v3(21),
        }
    }
}

/// Threads per workgroup of the probe shaders (one input row each).
pub const PROBE_WORKGROUP_SIZE: u32 = 64;

/// The optical depth table for one atmosphere plus the probe pipelines.
pub struct Probe {
    ctx: Context,
    atmosphere: wgpu::Buffer,
    lut: OpticalDepthLut,
    sky_luts: SkyLuts,
    functions: wgpu::ComputePipeline,
    sky: wgpu::ComputePipeline,
}

impl Probe {
    /// Builds the optical depth table of `atm` on the GPU.
    pub fn new(ctx: &Context, atm: &Atmosphere) -> Result<Self> {
        atm.validate()?;
        let atmosphere = ctx.uniform_buffer("atmosphere", &GpuAtmosphere::from(atm));
        let lut = OpticalDepthLut::new(ctx);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        lut.encode(ctx, &mut encoder, &atmosphere, None);
        let sky_luts = SkyLuts::new(ctx);
        sky_luts.encode(ctx, &mut encoder, &atmosphere, &lut.view, None);
        ctx.queue.submit([encoder.finish()]);
        Ok(Self {
            ctx: ctx.clone(),
            atmosphere,
            lut,
            sky_luts,
            functions: compute_pipeline(&ctx.device, "probe_functions"),
            sky: compute_pipeline(&ctx.device, "probe_sky"),
        })
    }

    pub fn lut(&self) -> &OpticalDepthLut {
        &self.lut
    }

    /// The multiple-scattering and sky irradiance tables of the atmosphere.
    pub fn sky_luts(&self) -> &SkyLuts {
        &self.sky_luts
    }

    fn run(
        &self,
        pipeline: &wgpu::ComputePipeline,
        frame_entries: &[(u32, wgpu::BindingResource<'_>)],
        inputs: &[[f32; 4]],
        output_floats: usize,
    ) -> Result<Vec<f32>> {
        let device = &self.ctx.device;
        let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("probe inputs"),
            contents: bytemuck::cast_slice(inputs),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let size = (output_floats * 4) as u64;
        let output = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("probe outputs"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("probe staging"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let g0 = bind_group(device, "probe frame", &pipeline.get_bind_group_layout(0), frame_entries);
        let g1 = bind_group(
            device,
            "probe io",
            &pipeline.get_bind_group_layout(1),
            &[(0, input.as_entire_binding()), (1, output.as_entire_binding())],
        );
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &g0, &[]);
            pass.set_bind_group(1, &g1, &[]);
            pass.dispatch_workgroups((inputs.len() as u32).div_ceil(PROBE_WORKGROUP_SIZE), 1, 1);
        }
        encoder.copy_buffer_to_buffer(&output, 0, &staging, 0, size);
        self.ctx.queue.submit([encoder.finish()]);
        Ok(bytemuck::cast_slice(&self.ctx.read_buffer(&staging)?).to_vec())
    }

    /// Evaluates the shared functions at inputs (r, mu, mu_s, nu).
    pub fn functions(&self, inputs: &[[f32; 4]]) -> Result<Vec<ProbedFunctions>> {
        let out = self.run(
            &self.functions,
            &[(0, self.atmosphere.as_entire_binding()), (2, wgpu::BindingResource::TextureView(&self.lut.view))],
            inputs,
            inputs.len() * PROBE_OUTPUTS,
        )?;
        Ok(out.chunks_exact(PROBE_OUTPUTS).map(ProbedFunctions::from_row).collect())
    }

    /// Single-scattered sky radiance along rays (altitude m, view zenith rad,
    /// view azimuth from the sun rad, sun zenith rad), with `steps` ray-march steps.
    pub fn sky(&self, rays: &[[f32; 4]], steps: u32) -> Result<Vec<[f32; 3]>> {
        let frame = GpuFrame { steps, ..bytemuck::Zeroable::zeroed() };
        let frame = self.ctx.uniform_buffer("probe frame", &frame);
        let out = self.run(
            &self.sky,
            &[
                (0, self.atmosphere.as_entire_binding()),
                (1, frame.as_entire_binding()),
                (2, wgpu::BindingResource::TextureView(&self.lut.view)),
                (5, wgpu::BindingResource::TextureView(&self.sky_luts.multiple_scattering_view)),
            ],
            rays,
            rays.len() * 4,
        )?;
        Ok(out.chunks_exact(4).map(|c| [c[0], c[1], c[2]]).collect())
    }
}

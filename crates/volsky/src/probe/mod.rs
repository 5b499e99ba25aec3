//! GPU probes: tiny compute passes that evaluate shared WGSL functions at
//! given inputs, for the probe tests and `volsky probe`.

pub mod compare;

use crate::atmosphere::{OpticalDepthLut, SkyLuts};
pub use crate::constants::{
    PROBE_MEDIA_OUTPUTS, PROBE_MEDIA_ROWS, PROBE_OUTPUTS, PROBE_REFINEMENT_OUTPUTS, PROBE_REFINEMENT_ROWS,
    PROBE_UNWARP_OUTPUTS, PROBE_UNWARP_ROWS, PROBE_WORKGROUP_SIZE,
};
use crate::error::Result;
use crate::gpu::{bind_group, Context, FramePipeline};
use crate::params::Atmosphere;
use crate::reference::media::MediaFrame;
use crate::resources::media::MediaBuffers;
use crate::resources::uniforms::{GpuAtmosphere, GpuFrame};
use glam::DVec3;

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
    /// common::tree_walk's rectified_lit_fraction(mu, mu_s, nu), chen2011's
    /// rule, with the inputs standing for (z0, z1, d).
    pub rectified_lit_fraction: f32,
    /// common::multiple_scattering's air_source at (0, 0, r), the
    /// view and the sun in the xz plane at mu and mu_s, the sun's
    /// visibility (1 + mu) / 2. units: W m^-2 sr^-1 nm^-1
    pub air_source: [f32; 3],
    /// common::scattering's carry_by_source of that source by itself, from
    /// the transmittance to the top to the half ray's, over a stretch of
    /// 1 km (taken away for mu_s <= 0.3).
    pub carry_by_source: [f32; 3],
    /// common::multiple_scattering's quadratic_multiple_scattering of the
    /// per-unit terms 2 km behind, at and 2 km ahead of (0, 0, r) along the
    /// view, at w = 0.3, as the source at the point's densities
    /// (multiple_scattering_from_per_unit). units: W m^-2 sr^-1 nm^-1 m^-1
    pub multiple_scattering_source: [f32; 3],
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
            rectified_lit_fraction: g[24],
            air_source: v3(25),
            carry_by_source: v3(28),
            multiple_scattering_source: v3(31),
        }
    }
}

/// The optical depth table for one atmosphere plus the probe pipelines.
pub struct Probe {
    ctx: Context,
    atmosphere: wgpu::Buffer,
    /// An all-zero frame uniform, for the probes that read none of it.
    zero_frame: wgpu::Buffer,
    lut: OpticalDepthLut,
    sky_luts: SkyLuts,
    functions: FramePipeline,
    sky: FramePipeline,
    unwarp: FramePipeline,
    refinement: FramePipeline,
    media: FramePipeline,
}

/// One point of probe_media.wgsl, by name (reference::media's twins).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbedFog {
    /// get_fog: units m^-1
    pub sigma_t: f32,
    pub sigma_s: f32,
    pub sigma_s_g: f32,
    /// fog_noise. units: 1
    pub noise: f32,
    /// get_fog_altitude. units: m
    pub altitude: f32,
    /// fog_optical_depth along the case's direction. units: 1
    pub optical_depth: f32,
}

/// integrate_media_scattering over one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbedMediaScattering {
    pub transmittance: [f32; 3],
    /// units: W m^-2 sr^-1 nm^-1
    pub inscatter: [f32; 3],
}

impl Probe {
    /// Builds the optical depth table of `atm` on the GPU.
    pub fn new(ctx: &Context, atm: &Atmosphere) -> Result<Self> {
        atm.validate()?;
        let atmosphere = ctx.uniform_buffer("atmosphere", &GpuAtmosphere::from(atm));
        let mut lut = OpticalDepthLut::new(ctx);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        lut.encode(ctx, &mut encoder, &atmosphere, None);
        let mut sky_luts = SkyLuts::new(ctx);
        sky_luts.encode(ctx, &mut encoder, &atmosphere, &lut.view, None);
        ctx.queue.submit([encoder.finish()]);
        Ok(Self {
            ctx: ctx.clone(),
            atmosphere,
            zero_frame: ctx.uniform_buffer("probe frame", &<GpuFrame as bytemuck::Zeroable>::zeroed()),
            lut,
            sky_luts,
            functions: FramePipeline::new(ctx, "probe_functions"),
            sky: FramePipeline::new(ctx, "probe_sky"),
            unwarp: FramePipeline::new(ctx, "probe_unwarp"),
            refinement: FramePipeline::new(ctx, "probe_refinement"),
            media: FramePipeline::new(ctx, "probe_media"),
        })
    }

    pub fn lut(&self) -> &OpticalDepthLut {
        &self.lut
    }

    /// The multiple-scattering and sky irradiance tables of the atmosphere.
    pub fn sky_luts(&self) -> &SkyLuts {
        &self.sky_luts
    }

    /// Group 0 for the slots that `pipeline`'s shader uses (read by naga
    /// when it was built): the probe's atmosphere, `frame` and tables. The
    /// probes bind no shadow map and no terrain.
    fn frame_entries<'a>(
        &'a self,
        pipeline: &FramePipeline,
        frame: &'a wgpu::Buffer,
        media: Option<&'a MediaBuffers>,
    ) -> Vec<(u32, wgpu::BindingResource<'a>)> {
        let tv = wgpu::BindingResource::TextureView;
        pipeline
            .group0
            .iter()
            .map(|&slot| {
                let resource = match slot {
                    0 => self.atmosphere.as_entire_binding(),
                    1 => frame.as_entire_binding(),
                    2 => tv(&self.lut.view),
                    5 => tv(&self.sky_luts.multiple_scattering_view),
                    6 => tv(&self.sky_luts.sky_irradiance_view),
                    7..=15 => {
                        let m = media.expect("a probe that reads the media is given them");
                        match slot {
                            7 => m.uniform.as_entire_binding(),
                            8 => m.spheroids().as_entire_binding(),
                            9 => m.clusters().as_entire_binding(),
                            10 => m.volumes().as_entire_binding(),
                            11 => m.lights().as_entire_binding(),
                            12 => tv(&m.fog_shadow),
                            13 => tv(&m.fog_density),
                            14 => m.spot_shadow_matrices().as_entire_binding(),
                            _ => tv(&m.spot_shadow_atlas.view),
                        }
                    }
                    _ => panic!("a probe shader uses group-0 slot {slot}, which probes do not bind"),
                };
                (slot, resource)
            })
            .collect()
    }

    fn run(
        &self,
        pipeline: &FramePipeline,
        frame: &wgpu::Buffer,
        inputs: &[[f32; 4]],
        output_floats: usize,
    ) -> Result<Vec<f32>> {
        self.run_with_media(pipeline, frame, None, inputs, output_floats)
    }

    fn run_with_media(
        &self,
        pipeline: &FramePipeline,
        frame: &wgpu::Buffer,
        media: Option<&MediaBuffers>,
        inputs: &[[f32; 4]],
        output_floats: usize,
    ) -> Result<Vec<f32>> {
        let (ctx, device) = (&self.ctx, &self.ctx.device);
        let frame_entries = &self.frame_entries(pipeline, frame, media);
        let pipeline = &pipeline.pipeline;
        let input = ctx.create_buffer_init("probe inputs", bytemuck::cast_slice(inputs), wgpu::BufferUsages::STORAGE);
        let size = (output_floats * 4) as u64;
        let output =
            ctx.create_buffer("probe outputs", size, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
        let staging =
            ctx.create_buffer("probe staging", size, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
        let g0 = bind_group(ctx, "probe frame", &pipeline.get_bind_group_layout(0), frame_entries);
        let g1 = bind_group(
            ctx,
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

    /// Evaluates common::unwarp's blend_unwarp_samples on cases of
    /// PROBE_UNWARP_ROWS rows each (the layout in probe_unwarp.wgsl);
    /// returns PROBE_UNWARP_OUTPUTS floats per case.
    pub fn unwarp(&self, cases: &[[f32; 4]]) -> Result<Vec<f32>> {
        self.run_cases(&self.unwarp, cases, PROBE_UNWARP_ROWS, PROBE_UNWARP_OUTPUTS)
    }

    /// Evaluates common::refinement's tests on cases of PROBE_REFINEMENT_ROWS
    /// rows each (the layout in probe_refinement.wgsl); returns
    /// PROBE_REFINEMENT_OUTPUTS floats per case.
    pub fn refinement(&self, cases: &[[f32; 4]]) -> Result<Vec<f32>> {
        self.run_cases(&self.refinement, cases, PROBE_REFINEMENT_ROWS, PROBE_REFINEMENT_OUTPUTS)
    }

    /// A probe whose cases are `rows` input rows each and `outputs` floats
    /// out each, reading no frame uniform.
    fn run_cases(&self, pipeline: &FramePipeline, cases: &[[f32; 4]], rows: u32, outputs: u32) -> Result<Vec<f32>> {
        let n = cases.len() / rows as usize;
        self.run(pipeline, &self.zero_frame, cases, n * outputs as usize)
    }

    /// Evaluates the shared functions at inputs (r, mu, mu_s, nu).
    pub fn functions(&self, inputs: &[[f32; 4]]) -> Result<Vec<ProbedFunctions>> {
        let out = self.run(&self.functions, &self.zero_frame, inputs, inputs.len() * PROBE_OUTPUTS)?;
        Ok(out.chunks_exact(PROBE_OUTPUTS).map(ProbedFunctions::from_row).collect())
    }

    /// Single-scattered sky radiance along rays (altitude m, view zenith rad,
    /// view azimuth from the sun rad, sun zenith rad), with `steps` ray-march steps.
    pub fn sky(&self, rays: &[[f32; 4]], steps: u32) -> Result<Vec<[f32; 3]>> {
        let frame = GpuFrame { steps, ..bytemuck::Zeroable::zeroed() };
        let frame = self.ctx.uniform_buffer("probe frame", &frame);
        let out = self.run(&self.sky, &frame, rays, rays.len() * 4)?;
        Ok(out.chunks_exact(4).map(|c| [c[0], c[1], c[2]]).collect())
    }

    /// Runs probe_media.wgsl's cases with `media` bound and a frame uniform
    /// holding the planet centre and the sun.
    fn media_cases(
        &self,
        media: &MediaFrame,
        planet_center: DVec3,
        sun_direction: DVec3,
        cases: &[[f32; 4]],
    ) -> Result<Vec<f32>> {
        let mut buffers = MediaBuffers::new(&self.ctx);
        buffers.write(&self.ctx, media);
        let frame = GpuFrame {
            planet_center: planet_center.as_vec3().to_array(),
            sun_direction: sun_direction.as_vec3().to_array(),
            ..bytemuck::Zeroable::zeroed()
        };
        let frame = self.ctx.uniform_buffer("probe frame", &frame);
        let n = cases.len() / PROBE_MEDIA_ROWS as usize;
        self.run_with_media(&self.media, &frame, Some(&buffers), cases, n * PROBE_MEDIA_OUTPUTS as usize)
    }

    /// The fog at camera-relative points, and its optical depth from each
    /// along a unit direction for a length (negative: to infinity), with
    /// `steps` steps through the clusters and volumes.
    pub fn fog_points(
        &self,
        media: &MediaFrame,
        planet_center: DVec3,
        points: &[(DVec3, DVec3, f64)],
        steps: u32,
    ) -> Result<Vec<ProbedFog>> {
        let cases: Vec<[f32; 4]> = points
            .iter()
            .flat_map(|(p, dir, d)| {
                let (p, dir) = (p.as_vec3(), dir.as_vec3());
                [[p.x, p.y, p.z, 0.0], [dir.x, dir.y, dir.z, *d as f32], [0.0, steps as f32, 0.0, 0.0]]
            })
            .collect();
        let out = self.media_cases(media, planet_center, DVec3::Z, &cases)?;
        Ok(out
            .chunks_exact(PROBE_MEDIA_OUTPUTS as usize)
            .map(|g| ProbedFog {
                sigma_t: g[0],
                sigma_s: g[1],
                sigma_s_g: g[2],
                noise: g[3],
                altitude: g[4],
                optical_depth: g[5],
            })
            .collect())
    }

    /// integrate_media_scattering along camera-relative segments (from, to),
    /// `steps` steps, with `flags` (constants::MEDIA_AIR, MEDIA_AMBIENT).
    /// Each march runs as chunks within constants::BRUTE_CHUNK_LOOP_BUDGET,
    /// one invocation each, composed here: L = L_a + T_a L_b, T = T_a T_b.
    pub fn media_segments(
        &self,
        media: &MediaFrame,
        planet_center: DVec3,
        sun_direction: DVec3,
        segments: &[(DVec3, DVec3)],
        steps: u32,
        flags: u32,
    ) -> Result<Vec<ProbedMediaScattering>> {
        let counts = [media.clusters.len(), media.spheroids.len(), media.volumes.len(), media.lights.len()];
        let per_step = crate::world::media::loop_iterations_per_step(counts, media.noise_octaves, media.shadow_steps);
        let chunk = crate::world::media::chunk_steps(steps, per_step);
        let chunks = steps.div_ceil(chunk);
        let cases: Vec<[f32; 4]> = segments
            .iter()
            .flat_map(|(a, b)| {
                let (a, b) = (a.as_vec3(), b.as_vec3());
                (0..chunks).flat_map(move |k| {
                    let (first, end) = (k * chunk, ((k + 1) * chunk).min(steps));
                    [[a.x, a.y, a.z, 1.0], [b.x, b.y, b.z, 0.0], [flags as f32, steps as f32, first as f32, end as f32]]
                })
            })
            .collect();
        let out = self.media_cases(media, planet_center, sun_direction, &cases)?;
        let per_segment = PROBE_MEDIA_OUTPUTS as usize * chunks as usize;
        Ok(out
            .chunks_exact(per_segment)
            .map(|segment| {
                let mut result = ProbedMediaScattering { transmittance: [1.0; 3], inscatter: [0.0; 3] };
                for g in segment.chunks_exact(PROBE_MEDIA_OUTPUTS as usize) {
                    for c in 0..3 {
                        result.inscatter[c] += result.transmittance[c] * g[3 + c];
                        result.transmittance[c] *= g[c];
                    }
                }
                result
            })
            .collect())
    }
}

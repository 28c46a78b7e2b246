//! The GPU backend: adapter policy and device ([`context`]), the reduced-model kernel's WGSL
//! source ([`shader`]) and its exact-float SPIR-V ([`spirv`]), its compute pipeline
//! ([`pipeline`]), the ensemble runner ([`ensemble`]), and the smoke kernel that checks an
//! adapter computes what the CPU does.

pub mod context;
pub mod ensemble;
pub mod pipeline;
pub mod shader;
pub mod spirv;

pub use context::{GpuContext, Policy};

use crate::error::Result;

/// The smoke shader source (see `shaders/smoke.wgsl`).
pub const SMOKE_WGSL: &str = include_str!("../../shaders/smoke.wgsl");

/// Loop-limit probe: one invocation counts the passes of a loop of `io[0]` passes.
const LOOP_PROBE_WGSL: &str = "@group(0) @binding(0) var<storage, read_write> io: array<u32, 2>;
@compute @workgroup_size(1)
fn probe() {
    var passes = 0u;
    for (var i = 0u; i < io[0]; i++) {
        passes = i + 1u;
    }
    io[1] = passes;
}
";

/// Passes the loop-limit probe asks for (far more than any limit known, far fewer than a watchdog
/// notices).
const LOOP_PROBE_PASSES: u32 = 1 << 22;

impl GpuContext {
    /// The most loop passes one invocation runs in all, where the adapter has such a limit:
    /// Mesa's llvmpipe (lavapipe) gives all the loops of an invocation one shared budget of 65535
    /// passes (`LP_MAX_TGSI_LOOP_ITERATIONS`) and then silently ends every loop after its current
    /// pass. Measured once per context with a one-loop kernel; `None` where the probe loop ran to
    /// its end.
    pub fn loop_limit(&self) -> Result<Option<u32>> {
        if let Some(l) = self.loop_limit.get() {
            return Ok(*l);
        }
        use wgpu::util::DeviceExt;
        let dev = &self.device;
        let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("loop probe"),
            source: wgpu::ShaderSource::Wgsl(LOOP_PROBE_WGSL.into()),
        });
        let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("loop probe"),
            layout: None,
            module: &module,
            entry_point: Some("probe"),
            compilation_options: Default::default(),
            cache: None,
        });
        let io = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("loop probe"),
            contents: bytemuck::cast_slice(&[LOOP_PROBE_PASSES, 0u32]),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        });
        let staging = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loop probe staging"),
            size: 8,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("loop probe"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: io.as_entire_binding() }],
        });
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loop probe") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("loop probe"), timestamp_writes: None });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        enc.copy_buffer_to_buffer(&io, 0, &staging, 0, 8);
        self.queue.submit([enc.finish()]);
        let out: Vec<u32> = bytemuck::pod_collect_to_vec(&self.read(&staging, std::time::Duration::from_secs(60))?);
        let limit = (out[1] < LOOP_PROBE_PASSES).then_some(out[1]);
        Ok(*self.loop_limit.get_or_init(|| limit))
    }

    /// Run the smoke kernel on `x` and read the result back.
    pub fn smoke(&self, x: &[f32]) -> Result<Vec<f32>> {
        use wgpu::util::DeviceExt;
        let dev = &self.device;
        let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("smoke"),
            source: wgpu::ShaderSource::Wgsl(SMOKE_WGSL.into()),
        });
        let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("smoke"),
            layout: None,
            module: &module,
            entry_point: Some("smoke"),
            compilation_options: Default::default(),
            cache: None,
        });
        let bytes = (std::mem::size_of_val(x)) as u64;
        let input = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("x"),
            contents: bytemuck::cast_slice(x),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let output = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("y"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let staging = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("smoke"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: input.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: output.as_entire_binding() },
            ],
        });
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("smoke") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("smoke"), timestamp_writes: None });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups((x.len() as u32).div_ceil(64), 1, 1);
        }
        enc.copy_buffer_to_buffer(&output, 0, &staging, 0, bytes);
        self.queue.submit([enc.finish()]);
        let bytes = self.read(&staging, std::time::Duration::from_secs(60))?;
        Ok(bytemuck::pod_collect_to_vec::<u8, f32>(&bytes))
    }
}

/// CPU mirror of `shaders/smoke.wgsl` (keep in sync): y = 0.5 x² + 1.25 in f32.
pub fn smoke_cpu(x: &[f32]) -> Vec<f32> {
    x.iter().map(|&v| 0.5 * v * v + 1.25).collect()
}

//! The wgpu context and the adapter policy.
//!
//! `ROTORSWEEP_GPU` selects the policy: `require` (CI: a missing adapter is an error), `auto`
//! (default: use an adapter when there is one) or `off`. `WGPU_BACKEND`, `WGPU_ADAPTER_NAME` and
//! `WGPU_POWER_PREF` are honoured through `wgpu::util`. Software adapters (Mesa lavapipe, device
//! type `Cpu`) are accepted; `ROTORSWEEP_GPU_FALLBACK=1` asks for the fallback adapter only.

use crate::error::{Error, Result};

/// The smoke shader source (see `shaders/smoke.wgsl`).
pub const SMOKE_WGSL: &str = include_str!("../../shaders/smoke.wgsl");

/// How GPU use is decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Policy {
    /// A missing adapter is an error.
    Require,
    /// Use an adapter when one is found.
    Auto,
    /// Never touch the GPU.
    Off,
}

impl Policy {
    /// Read `ROTORSWEEP_GPU` (unset: `auto`).
    pub fn from_env() -> Result<Self> {
        match std::env::var("ROTORSWEEP_GPU").as_deref() {
            Err(_) | Ok("") | Ok("auto") => Ok(Policy::Auto),
            Ok("require") => Ok(Policy::Require),
            Ok("off") => Ok(Policy::Off),
            Ok(other) => Err(Error::invalid("ROTORSWEEP_GPU", other, "must be one of require, auto, off")),
        }
    }
}

/// An adapter, its device and queue.
pub struct GpuContext {
    /// The adapter's description (name, backend, device type).
    pub info: wgpu::AdapterInfo,
    /// The device, with the adapter's full limits.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl GpuContext {
    /// Request an adapter and a device. `Ok(None)` when no adapter exists (the caller applies the
    /// policy); errors only for device creation failures.
    pub fn new() -> Result<Option<Self>> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let fallback = std::env::var("ROTORSWEEP_GPU_FALLBACK").is_ok_and(|v| v == "1");
        let adapter = if fallback {
            pollster::block_on(
                instance.request_adapter(&wgpu::RequestAdapterOptions { force_fallback_adapter: true, ..Default::default() }),
            )
        } else {
            pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(&instance, None))
        };
        let Ok(adapter) = adapter else { return Ok(None) };
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("rotorsweep"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("request_device on {}: {e}", info.name)))?;
        Ok(Some(GpuContext { info, device, queue }))
    }

    /// One line naming the adapter: name, backend, device type, driver.
    pub fn describe(&self) -> String {
        format!("{} ({:?}, {:?}, {} {})", self.info.name, self.info.backend, self.info.device_type, self.info.driver, self.info.driver_info)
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
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        dev.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Error::Gpu(format!("poll: {e}")))?;
        rx.recv().map_err(|e| Error::Gpu(format!("map callback: {e}")))?.map_err(|e| Error::Gpu(format!("map_async: {e}")))?;
        let out = {
            let view = slice.get_mapped_range().map_err(|e| Error::Gpu(format!("get_mapped_range: {e}")))?;
            bytemuck::cast_slice::<u8, f32>(&view).to_vec()
        };
        staging.unmap();
        Ok(out)
    }
}

/// CPU mirror of `shaders/smoke.wgsl` (keep in sync): y = 0.5 x² + 1.25 in f32.
pub fn smoke_cpu(x: &[f32]) -> Vec<f32> {
    x.iter().map(|&v| 0.5 * v * v + 1.25).collect()
}

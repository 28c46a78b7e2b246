//! The wgpu adapter policy, adapter choice and device.
//!
//! `ROTORSWEEP_GPU` selects the policy: `require` (CI: a missing adapter is an error), `auto`
//! (default: use an adapter when there is one) or `off`. Adapter choice: `WGPU_ADAPTER_NAME` (a
//! substring of the name) when set; otherwise hardware first (discrete, integrated, virtual),
//! then a software adapter (Mesa lavapipe, device type `Cpu`) when nothing else exists, or first
//! when `ROTORSWEEP_GPU_FALLBACK=1` asks for it. `WGPU_BACKEND` restricts the backends.
//! The device gets the adapter's own limits, and `SHADER_F64`, `TIMESTAMP_QUERY` and
//! `PASSTHROUGH_SHADERS` where the adapter has them (the f64 kernel, GPU timings, and the
//! exact-float SPIR-V kernel of [`super::spirv`]).

use crate::error::{Error, Result};
use std::sync::{Arc, Mutex};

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

/// The compute pipelines of a context and their group-0 layouts, by (f64, workgroup size,
/// exact-float SPIR-V).
pub type Pipelines = std::collections::HashMap<(bool, u32, bool), (wgpu::ComputePipeline, wgpu::BindGroupLayout)>;

/// An adapter, its device and queue.
pub struct GpuContext {
    /// The adapter's description (name, backend, device type).
    pub info: wgpu::AdapterInfo,
    /// The device, with the adapter's full limits.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The first device error not caught by an error scope, or the device-lost message.
    pub errors: Arc<Mutex<Option<String>>>,
    /// Compute pipelines built so far (`super::pipeline::pipeline` builds them).
    pub pipelines: Mutex<Pipelines>,
    /// The adapter's loop-pass limit per invocation, once measured ([`GpuContext::loop_limit`]).
    pub loop_limit: std::sync::OnceLock<Option<u32>>,
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// True for an adapter (backend, features) that loads SPIR-V as it is: Vulkan with
/// `PASSTHROUGH_SHADERS` (the exact-float kernel, [`super::spirv`]).
pub fn loads_spirv(info: &wgpu::AdapterInfo, features: wgpu::Features) -> bool {
    info.backend == wgpu::Backend::Vulkan && features.contains(wgpu::Features::PASSTHROUGH_SHADERS)
}

/// Rank of an adapter: hardware first, software last; within a device type Vulkan first (the
/// exact-float SPIR-V kernel needs it), then Metal, DX12, GL.
fn rank(info: &wgpu::AdapterInfo, prefer_software: bool) -> (u32, u32) {
    let backend = match info.backend {
        wgpu::Backend::Vulkan => 0,
        wgpu::Backend::Metal => 1,
        wgpu::Backend::Dx12 => 2,
        wgpu::Backend::Gl => 3,
        _ => 4,
    };
    (device_rank(info.device_type, prefer_software), backend)
}

/// Rank of a device type: hardware first, software last.
fn device_rank(t: wgpu::DeviceType, prefer_software: bool) -> u32 {
    let r = match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    if prefer_software && t == wgpu::DeviceType::Cpu {
        0
    } else {
        r + 1
    }
}

/// Every adapter wgpu finds on the backends `WGPU_BACKEND` allows (all when unset).
pub fn adapters() -> Vec<wgpu::Adapter> {
    let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
    pollster::block_on(instance().enumerate_adapters(backends))
}

impl GpuContext {
    /// Choose an adapter and create its device. `Ok(None)` when no adapter exists (the caller
    /// applies the policy); errors for device creation failures.
    pub fn new() -> Result<Option<Self>> {
        let software = std::env::var("ROTORSWEEP_GPU_FALLBACK").is_ok_and(|v| v == "1");
        let mut list = adapters();
        if let Ok(name) = std::env::var("WGPU_ADAPTER_NAME") {
            let name = name.to_lowercase();
            list.retain(|a| a.get_info().name.to_lowercase().contains(&name));
        }
        list.sort_by_key(|a| rank(&a.get_info(), software));
        let Some(adapter) = list.into_iter().next() else { return Ok(None) };
        let info = adapter.get_info();
        let wanted = wgpu::Features::SHADER_F64 | wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::PASSTHROUGH_SHADERS;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("rotorsweep"),
            required_features: adapter.features() & wanted,
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("request_device on {}: {e}", info.name)))?;
        let errors: Arc<Mutex<Option<String>>> = Arc::new(Mutex::new(None));
        let e1 = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut g = e1.lock().unwrap_or_else(|p| p.into_inner());
            g.get_or_insert_with(|| e.to_string());
        }));
        let e2 = errors.clone();
        device.set_device_lost_callback(move |reason, msg| {
            let mut g = e2.lock().unwrap_or_else(|p| p.into_inner());
            g.get_or_insert_with(|| format!("device lost ({reason:?}): {msg}"));
        });
        Ok(Some(GpuContext { info, device, queue, errors, pipelines: Mutex::new(Default::default()), loop_limit: Default::default() }))
    }

    /// The adapter the policy `ROTORSWEEP_GPU` allows: `None` under `off`, or under `auto` when
    /// there is none; an error under `require` when there is none.
    pub fn from_policy() -> Result<Option<Self>> {
        match Policy::from_env()? {
            Policy::Off => Ok(None),
            Policy::Auto => Self::new(),
            Policy::Require => Self::new()?.map(Some).ok_or_else(|| {
                Error::Gpu("ROTORSWEEP_GPU=require but no adapter was found (install a Vulkan driver, e.g. mesa-vulkan-drivers)".into())
            }),
        }
    }

    /// One line naming the adapter: name, backend, device type, driver.
    pub fn describe(&self) -> String {
        format!("{} ({:?}, {:?}, {} {})", self.info.name, self.info.backend, self.info.device_type, self.info.driver, self.info.driver_info)
    }

    /// True when the device loads SPIR-V as it is (the exact-float kernel, [`super::spirv`]):
    /// Vulkan adapters with `PASSTHROUGH_SHADERS`.
    pub fn has_passthrough(&self) -> bool {
        loads_spirv(&self.info, self.device.features())
    }

    /// True when the device runs the f64 kernel.
    pub fn has_f64(&self) -> bool {
        self.device.features().contains(wgpu::Features::SHADER_F64)
    }

    /// Fail with the first device error recorded since the last check (validation error outside
    /// an error scope, out of memory, device lost).
    pub fn check(&self) -> Result<()> {
        let mut g = self.errors.lock().unwrap_or_else(|p| p.into_inner());
        match g.take() {
            Some(e) => Err(Error::Gpu(format!("{}: {e}", self.info.name))),
            None => Ok(()),
        }
    }

    /// Wait for the queue's work with a timeout; an error (device lost, timeout) is reported, never
    /// a hang.
    pub fn wait(&self, timeout: std::time::Duration) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(timeout) })
            .map_err(|e| Error::Gpu(format!("{}: waiting for the GPU failed ({e}); the device may be lost or hung", self.info.name)))?;
        self.check()
    }

    /// Read a buffer that has `MAP_READ` back to the host.
    pub fn read(&self, staging: &wgpu::Buffer, timeout: std::time::Duration) -> Result<Vec<u8>> {
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait(timeout)?;
        rx.recv().map_err(|e| Error::Gpu(format!("map callback: {e}")))?.map_err(|e| Error::Gpu(format!("map_async: {e}")))?;
        let out = {
            let view = slice.get_mapped_range().map_err(|e| Error::Gpu(format!("get_mapped_range: {e}")))?;
            view.to_vec()
        };
        staging.unmap();
        Ok(out)
    }
}

//! `rotorsweep adapters`: what wgpu finds (name, backend, device type, f64, timestamps, limits),
//! and which one `run` would choose.

use super::emit;
use rotorsweep::error::Result;
use serde::Serialize;

/// Arguments of `rotorsweep adapters`.
#[derive(Debug, clap::Args)]
pub struct AdaptersArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// One adapter.
#[derive(Debug, Serialize)]
pub struct AdapterReport {
    /// Name.
    pub name: String,
    /// Backend (Vulkan, Metal, Dx12, Gl).
    pub backend: String,
    /// Device type (DiscreteGpu, IntegratedGpu, Cpu, …).
    pub device_type: String,
    /// Driver and its version.
    pub driver: String,
    /// Runs the f64 kernel (SHADER_F64).
    pub f64: bool,
    /// Has timestamp queries (GPU time in the results).
    pub timestamps: bool,
    /// Largest storage binding [bytes].
    pub max_storage_buffer_binding_size: u64,
    /// Largest buffer [bytes].
    pub max_buffer_size: u64,
    /// Workgroups per grid dimension.
    pub max_compute_workgroups_per_dimension: u32,
    /// Invocations per workgroup.
    pub max_compute_invocations_per_workgroup: u32,
    /// Runs the exact-float SPIR-V kernel (Vulkan with `PASSTHROUGH_SHADERS`), the one validated
    /// bit for bit against the f32 mirror; other adapters run only the WGSL kernel, which is off
    /// unless `ROTORSWEEP_GPU_EXPERIMENTAL=1`.
    pub exact_kernel: bool,
    /// Chosen by `run --backend gpu` (under the current environment; `auto` takes it when it is
    /// hardware with the exact kernel, else the CPU backend).
    pub chosen: bool,
}

/// `rotorsweep adapters`.
pub fn run(a: &AdaptersArgs) -> Result<()> {
    let chosen = rotorsweep::gpu::GpuContext::new().ok().flatten().map(|c| (c.info.name.clone(), c.info.backend));
    let list: Vec<AdapterReport> = rotorsweep::gpu::context::adapters()
        .iter()
        .map(|ad| {
            let i = ad.get_info();
            let l = ad.limits();
            let f = ad.features();
            let exact_kernel = rotorsweep::gpu::context::loads_spirv(&i, f);
            AdapterReport {
                exact_kernel,
                chosen: chosen.as_ref().is_some_and(|(n, b)| *n == i.name && *b == i.backend),
                name: i.name,
                backend: format!("{:?}", i.backend),
                device_type: format!("{:?}", i.device_type),
                driver: format!("{} {}", i.driver, i.driver_info).trim().to_string(),
                f64: f.contains(wgpu::Features::SHADER_F64),
                timestamps: f.contains(wgpu::Features::TIMESTAMP_QUERY),
                max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
                max_buffer_size: l.max_buffer_size,
                max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
                max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            }
        })
        .collect();
    emit(a.json, &list, |l| {
        if l.is_empty() {
            return "no adapter found (install a Vulkan driver, e.g. mesa-vulkan-drivers; the CPU backend needs none)\n".into();
        }
        l.iter()
            .map(|r| {
                format!(
                    "{}{} ({}, {}, {}): f64 {}, timestamps {}, exact kernel {}, storage binding {} MiB, {} workgroups/dim\n",
                    if r.chosen { "* " } else { "  " },
                    r.name,
                    r.backend,
                    r.device_type,
                    r.driver,
                    if r.f64 { "yes" } else { "no" },
                    if r.timestamps { "yes" } else { "no" },
                    if r.exact_kernel { "yes" } else { "no" },
                    r.max_storage_buffer_binding_size >> 20,
                    r.max_compute_workgroups_per_dimension
                )
            })
            .collect()
    })
}

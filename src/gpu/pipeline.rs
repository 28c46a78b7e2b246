//! How the reduced kernel reaches the driver: the shader path ([`ShaderPath`]: the exact-float
//! SPIR-V of [`super::spirv`], or the WGSL source of [`super::shader`]), group 0's bind-group layout
//! from `kernel::BINDINGS`, and the compute pipeline of a precision, workgroup size and path, built
//! once per context ([`pipeline`]: the context keeps them, `GpuContext::pipelines`). The ensemble
//! runner (`super::ensemble`) dispatches it.

use super::context::GpuContext;
use super::shader::{self, ENTRY};
use crate::error::{Error, Result};
use crate::reduced::kernel::{Access, BINDINGS};
use crate::reduced::Precision;

/// How the kernel is given to the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ShaderPath {
    /// naga's SPIR-V with `NoContraction` on every float operation, passed through
    /// ([`crate::gpu::spirv`]): every operation rounds as the Rust mirror's does.
    ExactSpirv,
    /// The WGSL source through wgpu: the driver may contract or rewrite float expressions.
    Wgsl,
}

/// Environment variable choosing the shader path: `exact` (default where the adapter has
/// `PASSTHROUGH_SHADERS`, an error elsewhere) or `wgsl`.
pub const SHADER_ENV: &str = "ROTORSWEEP_GPU_SHADER";

/// The shader path for `ctx`: `ROTORSWEEP_GPU_SHADER` when set, else exact SPIR-V where the
/// adapter loads SPIR-V as it is, else WGSL.
pub fn shader_path(ctx: &GpuContext) -> Result<ShaderPath> {
    match std::env::var(SHADER_ENV).as_deref() {
        Err(_) | Ok("") => Ok(if ctx.has_passthrough() { ShaderPath::ExactSpirv } else { ShaderPath::Wgsl }),
        Ok("wgsl") => Ok(ShaderPath::Wgsl),
        Ok("exact") if ctx.has_passthrough() => Ok(ShaderPath::ExactSpirv),
        Ok("exact") => Err(Error::Gpu(format!(
            "{SHADER_ENV}=exact: {} does not load SPIR-V as it is (needs Vulkan with PASSTHROUGH_SHADERS)",
            ctx.info.name
        ))),
        Ok(other) => Err(Error::invalid(SHADER_ENV, other, "must be exact or wgsl")),
    }
}

/// A compiled kernel: its pipeline, its bind-group layout (explicit: a passed-through module has
/// no reflection) and the shader path it was built from.
#[derive(Debug, Clone)]
pub struct Kernel {
    /// The compute pipeline.
    pub pipeline: wgpu::ComputePipeline,
    /// Group 0's layout (from `kernel::BINDINGS`).
    pub bind_layout: wgpu::BindGroupLayout,
    /// How the kernel reached the driver.
    pub path: ShaderPath,
}

/// The compute pipeline of a precision, workgroup size and shader path, built once per context
/// (shader errors are returned, not panicked on). The context keeps the pipeline and its layout
/// by (f64, workgroup size, exact-float SPIR-V): the key names the path, so the context needs no
/// type of this module.
pub fn pipeline(ctx: &GpuContext, precision: Precision, workgroup: u32, path: ShaderPath) -> Result<Kernel> {
    let key = (precision == Precision::F64, workgroup, path == ShaderPath::ExactSpirv);
    if let Some((pipeline, bind_layout)) = ctx.pipelines.lock().unwrap_or_else(|p| p.into_inner()).get(&key) {
        return Ok(Kernel { pipeline: pipeline.clone(), bind_layout: bind_layout.clone(), path });
    }
    let k = build_pipeline(ctx, precision, workgroup, path)?;
    ctx.pipelines.lock().unwrap_or_else(|p| p.into_inner()).insert(key, (k.pipeline.clone(), k.bind_layout.clone()));
    Ok(k)
}

/// Group 0 of the kernel, from [`BINDINGS`] (the declarations the prelude is generated from).
fn bind_layout(dev: &wgpu::Device) -> wgpu::BindGroupLayout {
    // A passed-through module has no reflection: the fixed-size bindings state their sizes here,
    // so an undersized buffer is a validation error, not a read past its end.
    let entries: Vec<wgpu::BindGroupLayoutEntry> = BINDINGS
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let ty = match b.access {
                Access::Read => wgpu::BufferBindingType::Storage { read_only: true },
                Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                Access::Uniform => wgpu::BufferBindingType::Uniform,
            };
            wgpu::BindGroupLayoutEntry {
                binding: i as u32,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty,
                    has_dynamic_offset: false,
                    min_binding_size: b.bytes.and_then(|n| std::num::NonZeroU64::new(n as u64)),
                },
                count: None,
            }
        })
        .collect();
    dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("reduced"), entries: &entries })
}

fn build_pipeline(ctx: &GpuContext, precision: Precision, workgroup: u32, path: ShaderPath) -> Result<Kernel> {
    if precision == Precision::F64 && !ctx.has_f64() {
        return Err(Error::Gpu(format!("{} has no SHADER_F64: run with --precision f32 or on the CPU backend", ctx.info.name)));
    }
    let lim = ctx.device.limits();
    if workgroup == 0 || workgroup > lim.max_compute_workgroup_size_x || workgroup > lim.max_compute_invocations_per_workgroup {
        return Err(Error::invalid("workgroup", workgroup, format!("must be in 1..={}", lim.max_compute_workgroup_size_x)));
    }
    let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = match path {
        ShaderPath::Wgsl => {
            let src = shader::source(precision, workgroup);
            let desc = wgpu::ShaderModuleDescriptor { label: Some("reduced"), source: wgpu::ShaderSource::Wgsl(src.into()) };
            // Checked (bounds checks, loop bounding): a trajectory that goes wrong cannot read or
            // write outside its buffers, and loops the compiler cannot count are not unrolled (on
            // lavapipe the unchecked module compiles several times slower).
            ctx.device.create_shader_module(desc)
        }
        ShaderPath::ExactSpirv => {
            // The same checks, written by naga with wgpu's own Vulkan options (`spirv_of`).
            let (words, _) = super::spirv::exact_kernel(precision, workgroup)?;
            let entry = [wgpu::PassthroughShaderEntryPoint { name: ENTRY.into(), workgroup_size: (workgroup, 1, 1) }];
            let desc = wgpu::ShaderModuleDescriptorPassthrough {
                label: Some("reduced (exact SPIR-V)"),
                entry_points: entry[..].into(),
                spirv: Some(words.into()),
                ..Default::default()
            };
            // SAFETY: the words are naga's SPIR-V of a module naga validated, with only
            // `OpDecorate … NoContraction` added on float arithmetic results (valid SPIR-V); the
            // explicit layout below matches the module's bindings (both from `kernel::BINDINGS`).
            unsafe { ctx.device.create_shader_module_passthrough(desc) }
        }
    };
    let bind = bind_layout(&ctx.device);
    let layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("reduced"),
        bind_group_layouts: &[Some(&bind)],
        immediate_size: 0,
    });
    let pipe = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("reduced"),
        layout: Some(&layout),
        module: &module,
        entry_point: Some(ENTRY),
        compilation_options: Default::default(),
        cache: None,
    });
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::Gpu(format!("{}: the reduced kernel does not compile: {e}", ctx.info.name)));
    }
    ctx.check()?;
    Ok(Kernel { pipeline: pipe, bind_layout: bind, path })
}

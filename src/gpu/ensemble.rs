//! The GPU backend of an ensemble: the buffers of [`Ensemble`] uploaded as they are, one
//! invocation of `advance_main` (`shaders/reduced/advance.wgsl`) per trajectory, integration in
//! chunks of steps per submission until every trajectory has finished, then the state read back
//! into the ensemble (from where `Ensemble::result` reads the harmonics, as on the CPU).
//!
//! Ensembles larger than one storage binding are split into batches that each fit (the state
//! buffer is the largest: 3.3 kB per trajectory in f32); grids of more than the adapter's
//! workgroups per dimension use a 2-D grid. The chunk length adapts so that one submission lasts
//! about `target_ms` (no submission near a driver watchdog); the result does not depend on it, nor
//! on the batch or workgroup size (tested).
//!
//! On an adapter with a loop-pass limit per invocation ([`GpuContext::loop_limit`]: llvmpipe,
//! 65535 passes for all loops together, then every loop is cut short silently; one RK4 step of
//! two breathing cracks takes about 20 000) each submission is one dispatch per step, so every
//! invocation runs a single step. The kernel checks at the end of each dispatch that its loops
//! ran to their ends (`FAIL_LOOP_LIMIT`); a cut step is an error here, never a result.

use super::context::GpuContext;
use super::shader::{self, ENTRY};
use crate::error::{Error, Result};
use crate::reduced::ensemble::Ensemble;
use crate::reduced::kernel::{Access, Control, Real, State, StateInts, Traj, BINDINGS, FAIL_LOOP_LIMIT, PHASE_DONE};
use crate::reduced::Precision;
use std::time::{Duration, Instant};
use wgpu::util::DeviceExt;

/// Environment variable that lets the WGSL kernel run (`1`) on adapters that cannot load the
/// exact-float SPIR-V ([`ShaderPath::Wgsl`]): not validated, for debugging only.
pub const EXPERIMENTAL_ENV: &str = "ROTORSWEEP_GPU_EXPERIMENTAL";

/// Why the WGSL path is off by default: through WGSL the driver may contract or rewrite float
/// expressions (naga writes no `NoContraction`); on lavapipe that made the kernel differ from its
/// f32 mirror by 1 ulp from the first step on and the trajectories drift apart (docs/GPU.md). A
/// wrong result must never look right, so only the exact-float SPIR-V kernel runs unless asked.
pub const WGSL_NOT_VALIDATED: &str = "this adapter cannot load the exact-float SPIR-V kernel (it needs Vulkan with PASSTHROUGH_SHADERS), \
     and through WGSL the driver may fuse or rewrite float operations, so its results are not validated against the f32 mirror \
     (docs/GPU.md); use --backend cpu, or set ROTORSWEEP_GPU_EXPERIMENTAL=1 to run the WGSL kernel anyway for debugging";

/// True when the WGSL kernel may run ([`EXPERIMENTAL_ENV`] = 1).
pub fn wgsl_enabled() -> bool {
    std::env::var(EXPERIMENTAL_ENV).is_ok_and(|v| v == "1")
}

/// Check that `ctx` runs a validated kernel: the exact-float SPIR-V, or the WGSL one when
/// [`EXPERIMENTAL_ENV`] asks for it. Returns the shader path.
pub fn validated_path(ctx: &GpuContext) -> Result<ShaderPath> {
    let path = shader_path(ctx)?;
    if path == ShaderPath::Wgsl && !wgsl_enabled() {
        return Err(Error::Gpu(format!("{}: {WGSL_NOT_VALIDATED}", ctx.info.name)));
    }
    Ok(path)
}

/// A kernel precision the GPU runs.
pub trait GpuReal: Real + bytemuck::Pod
where
    Traj<Self>: bytemuck::Pod,
    State<Self>: bytemuck::Pod,
{
    /// The precision.
    const PRECISION: Precision;
}
impl GpuReal for f32 {
    const PRECISION: Precision = Precision::F32;
}
impl GpuReal for f64 {
    const PRECISION: Precision = Precision::F64;
}

/// Settings of the GPU backend.
#[derive(Debug, Clone)]
pub struct GpuOptions {
    /// Invocations per workgroup.
    pub workgroup: u32,
    /// Steps per submission; `None`: adaptive, aiming at `target_ms` per submission.
    pub chunk_steps: Option<u32>,
    /// Aimed duration of one submission [ms] (adaptive chunks).
    pub target_ms: f64,
    /// Cap on one per-trajectory storage binding [bytes] below the adapter's (tests force small
    /// batches; the shared data is held to the adapter's limit only).
    pub max_binding_bytes: Option<u64>,
    /// Cap on workgroups per grid dimension below the adapter's (tests force 2-D grids).
    pub max_groups_per_dim: Option<u32>,
    /// Longest wait for one submission before the device is declared hung (generous: software
    /// adapters compile the kernel at its first dispatch, minutes on lavapipe).
    pub timeout: Duration,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            workgroup: shader::DEFAULT_WORKGROUP,
            chunk_steps: None,
            target_ms: 50.0,
            max_binding_bytes: None,
            max_groups_per_dim: None,
            timeout: Duration::from_secs(900),
        }
    }
}

/// What a GPU run reports.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct GpuStats {
    /// GPU time of the compute passes from timestamp queries [s] (`None` where the adapter has none).
    pub gpu_s: Option<f64>,
    /// Submissions.
    pub submissions: u64,
    /// Batches (ensemble split across bindings).
    pub batches: usize,
    /// Trajectories per batch at most.
    pub batch_size: usize,
    /// Workgroup grid of the largest batch (x, y).
    pub grid: (u32, u32),
    /// Dispatches (one per step where the adapter has a loop-pass limit).
    pub dispatches: u64,
    /// The adapter's loop-pass limit per invocation, if any.
    pub loop_limit: Option<u32>,
    /// How the kernel reached the driver (`None` before the first batch).
    pub shader: Option<ShaderPath>,
}

fn storage(dev: &wgpu::Device, label: &str, bytes: &[u8], extra: wgpu::BufferUsages) -> wgpu::Buffer {
    dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytes,
        usage: wgpu::BufferUsages::STORAGE | extra,
    })
}

fn staging(dev: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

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
/// (shader errors are returned, not panicked on).
pub fn pipeline(ctx: &GpuContext, precision: Precision, workgroup: u32, path: ShaderPath) -> Result<Kernel> {
    let key = (precision == Precision::F64, workgroup, path == ShaderPath::ExactSpirv);
    if let Some(p) = ctx.pipelines.lock().unwrap_or_else(|p| p.into_inner()).get(&key) {
        return Ok(p.clone());
    }
    let p = build_pipeline(ctx, precision, workgroup, path)?;
    ctx.pipelines.lock().unwrap_or_else(|p| p.into_inner()).insert(key, p.clone());
    Ok(p)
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

/// Advance every trajectory of `ens` to its end on the GPU.
pub fn advance_gpu<T: GpuReal>(ctx: &GpuContext, ens: &mut Ensemble<T>, opt: &GpuOptions) -> Result<GpuStats>
where
    Traj<T>: bytemuck::Pod,
    State<T>: bytemuck::Pod,
{
    let path = validated_path(ctx)?;
    let dev = &ctx.device;
    let kern = pipeline(ctx, T::PRECISION, opt.workgroup, path)?;
    let loop_limit = ctx.loop_limit()?;
    let lim = dev.limits();
    let adapter_bind = lim.max_storage_buffer_binding_size.min(lim.max_buffer_size);
    // The per-trajectory buffers may be capped below the adapter's limit (tests force batches).
    let max_bind = adapter_bind.min(opt.max_binding_bytes.unwrap_or(u64::MAX));
    let per = std::mem::size_of::<State<T>>().max(std::mem::size_of::<Traj<T>>()) as u64;
    let shared_bytes: &[u8] = bytemuck::cast_slice(&ens.data);
    if shared_bytes.len() as u64 > adapter_bind || per > max_bind {
        return Err(Error::Gpu(format!(
            "{}: the shared data ({} bytes, limit {adapter_bind}) or one trajectory ({per} bytes, limit {max_bind}) exceeds the largest storage binding",
            ctx.info.name,
            shared_bytes.len()
        )));
    }
    let batch = ((max_bind / per) as usize).clamp(1, ens.len().max(1));
    let max_dim = lim.max_compute_workgroups_per_dimension.min(opt.max_groups_per_dim.unwrap_or(u32::MAX)).max(1);
    let lay_buf = storage(dev, "layout", bytemuck::bytes_of(&ens.shared.layout), wgpu::BufferUsages::empty());
    let sh_buf = storage(dev, "shared", shared_bytes, wgpu::BufferUsages::empty());
    let ctl_buf = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("control"),
        size: std::mem::size_of::<Control>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let timestamps = dev.features().contains(wgpu::Features::TIMESTAMP_QUERY).then(|| {
        let set = dev.create_query_set(&wgpu::QuerySetDescriptor { label: Some("timestamps"), ty: wgpu::QueryType::Timestamp, count: 2 });
        let resolve = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamps resolve"),
            size: 16,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        (set, resolve, staging(dev, "timestamps staging", 16))
    });
    let period = ctx.queue.get_timestamp_period() as f64;
    let mut stats = GpuStats {
        batches: 0,
        batch_size: batch,
        gpu_s: timestamps.as_ref().map(|_| 0.0),
        loop_limit,
        shader: Some(kern.path),
        ..Default::default()
    };
    let mut chunk = opt.chunk_steps.unwrap_or(16).max(1);
    let n_rev = ens.shared.layout.steps_per_rev.max(1);
    let trace = std::env::var_os("ROTORSWEEP_GPU_TRACE").is_some();
    let mut b0 = 0usize;
    while b0 < ens.len() {
        let b1 = (b0 + batch).min(ens.len());
        let n = (b1 - b0) as u32;
        stats.batches += 1;
        let traj_buf = storage(dev, "traj", bytemuck::cast_slice(&ens.traj[b0..b1]), wgpu::BufferUsages::empty());
        let ints_buf = storage(dev, "traj ints", bytemuck::cast_slice(&ens.ints[b0..b1]), wgpu::BufferUsages::empty());
        let st_buf = storage(dev, "state", bytemuck::cast_slice(&ens.state[b0..b1]), wgpu::BufferUsages::COPY_SRC);
        let si_bytes: &[u8] = bytemuck::cast_slice(&ens.state_ints[b0..b1]);
        let si_buf = storage(dev, "state ints", si_bytes, wgpu::BufferUsages::COPY_SRC);
        let si_stage = staging(dev, "state ints staging", si_bytes.len() as u64);
        // In the order of BINDINGS: lay, sh, traj, tints, st, si, ctl.
        let bufs = [&lay_buf, &sh_buf, &traj_buf, &ints_buf, &st_buf, &si_buf, &ctl_buf];
        let entries: Vec<wgpu::BindGroupEntry> =
            bufs.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
        let bind =
            dev.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("reduced"), layout: &kern.bind_layout, entries: &entries });
        let groups = n.div_ceil(opt.workgroup);
        let (gx, gy) = if groups <= max_dim { (groups, 1) } else { (max_dim, groups.div_ceil(max_dim)) };
        if gy > max_dim {
            return Err(Error::Gpu(format!(
                "{n} trajectories need {gx} x {gy} workgroups: more than the adapter's {max_dim} per dimension"
            )));
        }
        stats.grid = (stats.grid.0.max(gx), stats.grid.1.max(gy));
        let mut steps = 0u64;
        loop {
            // The last submission stops at `max_steps` exactly.
            let this = (chunk as u64).min(ens.max_steps.saturating_sub(steps)).max(1) as u32;
            let (per_dispatch, dispatches) = if loop_limit.is_some() { (1, this) } else { (this, 1) };
            let ctl = Control { first: 0, count: n, n_steps: per_dispatch, row: gx * opt.workgroup };
            ctx.queue.write_buffer(&ctl_buf, 0, bytemuck::bytes_of(&ctl));
            let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("advance") });
            {
                let tw = timestamps.as_ref().map(|(set, _, _)| wgpu::ComputePassTimestampWrites {
                    query_set: set,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                });
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("advance"), timestamp_writes: tw });
                pass.set_pipeline(&kern.pipeline);
                pass.set_bind_group(0, &bind, &[]);
                for _ in 0..dispatches {
                    pass.dispatch_workgroups(gx, gy, 1);
                }
            }
            stats.dispatches += dispatches as u64;
            if let Some((set, resolve, ts_stage)) = &timestamps {
                enc.resolve_query_set(set, 0..2, resolve, 0);
                enc.copy_buffer_to_buffer(resolve, 0, ts_stage, 0, 16);
            }
            enc.copy_buffer_to_buffer(&si_buf, 0, &si_stage, 0, si_bytes.len() as u64);
            let t0 = Instant::now();
            ctx.queue.submit([enc.finish()]);
            stats.submissions += 1;
            let si_now: Vec<StateInts> = bytemuck::pod_collect_to_vec(&ctx.read(&si_stage, opt.timeout)?);
            let dt = t0.elapsed().as_secs_f64() * 1e3;
            if let Some((_, _, ts_stage)) = &timestamps {
                let t: Vec<u64> = bytemuck::pod_collect_to_vec(&ctx.read(ts_stage, opt.timeout)?);
                if t[1] > t[0] {
                    *stats.gpu_s.get_or_insert(0.0) += (t[1] - t[0]) as f64 * period * 1e-9;
                }
            }
            steps += this as u64;
            if let Some(i) = si_now.iter().position(|s| s.fail_code == FAIL_LOOP_LIMIT) {
                return Err(Error::Gpu(format!(
                    "{}: trajectory {}: the adapter cut the kernel's loops short in step {} (it allows {} loop passes per \
                     invocation; one step needs more): use --backend cpu",
                    ctx.info.name,
                    b0 + i,
                    si_now[i].fail_step + 1,
                    loop_limit.map_or("a limited number of".to_string(), |l| l.to_string())
                )));
            }
            if trace {
                let done = si_now.iter().filter(|s| s.phase == PHASE_DONE).count();
                let min_steps = si_now.iter().map(|s| s.steps).min().unwrap_or(0);
                crate::note!("gpu batch {}: {this} steps in {dt:.1} ms, {done}/{n} done, fewest steps {min_steps}", stats.batches);
            }
            if si_now.iter().all(|s| s.phase == PHASE_DONE) || steps >= ens.max_steps {
                break;
            }
            if opt.chunk_steps.is_none() {
                let scale = (opt.target_ms / dt.max(1e-3)).clamp(0.5, 2.0);
                chunk = ((chunk as f64 * scale) as u32).clamp(1, 4 * n_rev);
            }
        }
        // Read the state back.
        let st_bytes = std::mem::size_of_val(&ens.state[b0..b1]) as u64;
        let st_stage = staging(dev, "state staging", st_bytes);
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
        enc.copy_buffer_to_buffer(&st_buf, 0, &st_stage, 0, st_bytes);
        enc.copy_buffer_to_buffer(&si_buf, 0, &si_stage, 0, si_bytes.len() as u64);
        ctx.queue.submit([enc.finish()]);
        let st_now: Vec<State<T>> = bytemuck::pod_collect_to_vec(&ctx.read(&st_stage, opt.timeout)?);
        let si_now: Vec<StateInts> = bytemuck::pod_collect_to_vec(&ctx.read(&si_stage, opt.timeout)?);
        ens.state[b0..b1].copy_from_slice(&st_now);
        ens.state_ints[b0..b1].copy_from_slice(&si_now);
        b0 = b1;
    }
    Ok(stats)
}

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
use super::pipeline::{pipeline, Kernel};
use super::pipeline::{shader_path, ShaderPath};
use super::shader;
use crate::error::{Error, Result};
use crate::reduced::ensemble::Ensemble;
use crate::reduced::kernel::{Control, Real, State, StateInts, Traj, FAIL_LOOP_LIMIT, PHASE_DONE};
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

/// Advance every trajectory of `ens` to its end on the GPU: the pipeline, the batch size, the
/// buffers every batch shares ([`Run::new`]), then each batch in turn ([`Run::batch`]).
pub fn advance_gpu<T: GpuReal>(ctx: &GpuContext, ens: &mut Ensemble<T>, opt: &GpuOptions) -> Result<GpuStats>
where
    Traj<T>: bytemuck::Pod,
    State<T>: bytemuck::Pod,
{
    let path = validated_path(ctx)?;
    let kern = pipeline(ctx, T::PRECISION, opt.workgroup, path)?;
    let loop_limit = ctx.loop_limit()?;
    let (batch, max_dim) = batch_plan(ctx, ens, opt)?;
    let run = Run::new(ctx, ens, opt, kern, loop_limit, max_dim);
    let mut stats = GpuStats {
        batches: 0,
        batch_size: batch,
        gpu_s: run.timestamps.as_ref().map(|_| 0.0),
        loop_limit,
        shader: Some(run.kern.path),
        ..Default::default()
    };
    let mut chunk = opt.chunk_steps.unwrap_or(16).max(1);
    let mut b0 = 0usize;
    while b0 < ens.len() {
        let b1 = (b0 + batch).min(ens.len());
        stats.batches += 1;
        run.batch(ens, b0, b1, &mut chunk, &mut stats)?;
        b0 = b1;
    }
    Ok(stats)
}

/// Trajectories per batch (as many as one storage binding holds) and the workgroups per grid
/// dimension; an error when the shared data or one trajectory exceeds the largest binding.
fn batch_plan<T: GpuReal>(ctx: &GpuContext, ens: &Ensemble<T>, opt: &GpuOptions) -> Result<(usize, u32)>
where
    Traj<T>: bytemuck::Pod,
    State<T>: bytemuck::Pod,
{
    let lim = ctx.device.limits();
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
    Ok((batch, max_dim))
}

/// The timestamp queries of one compute pass: the query set, its resolve buffer and the staging
/// buffer it is read back through.
struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    stage: wgpu::Buffer,
}

/// What every batch of one [`advance_gpu`] call shares: the pipeline, the layout, shared-data and
/// control buffers, the timestamp queries (where the adapter has them) and the settings.
struct Run<'a> {
    ctx: &'a GpuContext,
    opt: &'a GpuOptions,
    kern: Kernel,
    loop_limit: Option<u32>,
    max_dim: u32,
    lay_buf: wgpu::Buffer,
    sh_buf: wgpu::Buffer,
    ctl_buf: wgpu::Buffer,
    timestamps: Option<Timestamps>,
    /// Nanoseconds per timestamp tick.
    period: f64,
    /// Steps per revolution (the adaptive chunk's cap is four revolutions).
    n_rev: u32,
    /// `ROTORSWEEP_GPU_TRACE`: one line per submission.
    trace: bool,
}

impl<'a> Run<'a> {
    /// Upload the layout and the shared data, create the control buffer and the timestamp queries.
    fn new<T: GpuReal>(
        ctx: &'a GpuContext,
        ens: &Ensemble<T>,
        opt: &'a GpuOptions,
        kern: Kernel,
        loop_limit: Option<u32>,
        max_dim: u32,
    ) -> Self
    where
        Traj<T>: bytemuck::Pod,
        State<T>: bytemuck::Pod,
    {
        let dev = &ctx.device;
        let lay_buf = storage(dev, "layout", bytemuck::bytes_of(&ens.shared.layout), wgpu::BufferUsages::empty());
        let sh_buf = storage(dev, "shared", bytemuck::cast_slice(&ens.data), wgpu::BufferUsages::empty());
        let ctl_buf = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("control"),
            size: std::mem::size_of::<Control>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let timestamps = dev.features().contains(wgpu::Features::TIMESTAMP_QUERY).then(|| {
            let set =
                dev.create_query_set(&wgpu::QuerySetDescriptor { label: Some("timestamps"), ty: wgpu::QueryType::Timestamp, count: 2 });
            let resolve = dev.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps resolve"),
                size: 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            Timestamps { set, resolve, stage: staging(dev, "timestamps staging", 16) }
        });
        let period = ctx.queue.get_timestamp_period() as f64;
        let n_rev = ens.shared.layout.steps_per_rev.max(1);
        let trace = std::env::var_os("ROTORSWEEP_GPU_TRACE").is_some();
        Run { ctx, opt, kern, loop_limit, max_dim, lay_buf, sh_buf, ctl_buf, timestamps, period, n_rev, trace }
    }

    /// Trajectories `b0..b1`: upload their buffers, submit chunks of steps until every one has
    /// finished or `max_steps` are taken (each chunk's length adapted to `target_ms` unless fixed),
    /// then read their state back into `ens`.
    fn batch<T: GpuReal>(&self, ens: &mut Ensemble<T>, b0: usize, b1: usize, chunk: &mut u32, stats: &mut GpuStats) -> Result<()>
    where
        Traj<T>: bytemuck::Pod,
        State<T>: bytemuck::Pod,
    {
        let (ctx, dev, opt) = (self.ctx, &self.ctx.device, self.opt);
        let n = (b1 - b0) as u32;
        let traj_buf = storage(dev, "traj", bytemuck::cast_slice(&ens.traj[b0..b1]), wgpu::BufferUsages::empty());
        let ints_buf = storage(dev, "traj ints", bytemuck::cast_slice(&ens.ints[b0..b1]), wgpu::BufferUsages::empty());
        let st_buf = storage(dev, "state", bytemuck::cast_slice(&ens.state[b0..b1]), wgpu::BufferUsages::COPY_SRC);
        let si_bytes: &[u8] = bytemuck::cast_slice(&ens.state_ints[b0..b1]);
        let si_buf = storage(dev, "state ints", si_bytes, wgpu::BufferUsages::COPY_SRC);
        let si_stage = staging(dev, "state ints staging", si_bytes.len() as u64);
        let si_len = si_bytes.len() as u64;
        // In the order of BINDINGS: lay, sh, traj, tints, st, si, ctl.
        let bufs = [&self.lay_buf, &self.sh_buf, &traj_buf, &ints_buf, &st_buf, &si_buf, &self.ctl_buf];
        let entries: Vec<wgpu::BindGroupEntry> =
            bufs.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
        let bind =
            dev.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("reduced"), layout: &self.kern.bind_layout, entries: &entries });
        let groups = n.div_ceil(opt.workgroup);
        let max_dim = self.max_dim;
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
            let this = (*chunk as u64).min(ens.max_steps.saturating_sub(steps)).max(1) as u32;
            let (si_now, dt) = self.submit(&bind, (gx, gy), n, this, (&si_buf, &si_stage, si_len), stats)?;
            steps += this as u64;
            if let Some(i) = si_now.iter().position(|s| s.fail_code == FAIL_LOOP_LIMIT) {
                return Err(Error::Gpu(format!(
                    "{}: trajectory {}: the adapter cut the kernel's loops short in step {} (it allows {} loop passes per \
                     invocation; one step needs more): use --backend cpu",
                    ctx.info.name,
                    b0 + i,
                    si_now[i].fail_step + 1,
                    self.loop_limit.map_or("a limited number of".to_string(), |l| l.to_string())
                )));
            }
            if self.trace {
                let done = si_now.iter().filter(|s| s.phase == PHASE_DONE).count();
                let min_steps = si_now.iter().map(|s| s.steps).min().unwrap_or(0);
                crate::note!("gpu batch {}: {this} steps in {dt:.1} ms, {done}/{n} done, fewest steps {min_steps}", stats.batches);
            }
            if si_now.iter().all(|s| s.phase == PHASE_DONE) || steps >= ens.max_steps {
                break;
            }
            if opt.chunk_steps.is_none() {
                let scale = (opt.target_ms / dt.max(1e-3)).clamp(0.5, 2.0);
                *chunk = ((*chunk as f64 * scale) as u32).clamp(1, 4 * self.n_rev);
            }
        }
        self.read_back(ens, b0, b1, &st_buf, (&si_buf, &si_stage, si_len))
    }

    /// One submission of `this` steps of a batch of `n` trajectories on the grid `(gx, gy)`
    /// (one dispatch per step where the adapter has a loop-pass limit); returns the integer
    /// state read back through `si` (buffer, staging buffer, bytes) and the submission's wall time [ms].
    fn submit(
        &self,
        bind: &wgpu::BindGroup,
        (gx, gy): (u32, u32),
        n: u32,
        this: u32,
        si: (&wgpu::Buffer, &wgpu::Buffer, u64),
        stats: &mut GpuStats,
    ) -> Result<(Vec<StateInts>, f64)> {
        let (ctx, dev, opt) = (self.ctx, &self.ctx.device, self.opt);
        let (si_buf, si_stage, si_len) = si;
        let (per_dispatch, dispatches) = if self.loop_limit.is_some() { (1, this) } else { (this, 1) };
        let ctl = Control { first: 0, count: n, n_steps: per_dispatch, row: gx * opt.workgroup };
        ctx.queue.write_buffer(&self.ctl_buf, 0, bytemuck::bytes_of(&ctl));
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("advance") });
        {
            let tw = self.timestamps.as_ref().map(|ts| wgpu::ComputePassTimestampWrites {
                query_set: &ts.set,
                beginning_of_pass_write_index: Some(0),
                end_of_pass_write_index: Some(1),
            });
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("advance"), timestamp_writes: tw });
            pass.set_pipeline(&self.kern.pipeline);
            pass.set_bind_group(0, bind, &[]);
            for _ in 0..dispatches {
                pass.dispatch_workgroups(gx, gy, 1);
            }
        }
        stats.dispatches += dispatches as u64;
        if let Some(ts) = &self.timestamps {
            enc.resolve_query_set(&ts.set, 0..2, &ts.resolve, 0);
            enc.copy_buffer_to_buffer(&ts.resolve, 0, &ts.stage, 0, 16);
        }
        enc.copy_buffer_to_buffer(si_buf, 0, si_stage, 0, si_len);
        let t0 = Instant::now();
        ctx.queue.submit([enc.finish()]);
        stats.submissions += 1;
        let si_now: Vec<StateInts> = bytemuck::pod_collect_to_vec(&ctx.read(si_stage, opt.timeout)?);
        let dt = t0.elapsed().as_secs_f64() * 1e3;
        if let Some(ts) = &self.timestamps {
            let t: Vec<u64> = bytemuck::pod_collect_to_vec(&ctx.read(&ts.stage, opt.timeout)?);
            if t[1] > t[0] {
                *stats.gpu_s.get_or_insert(0.0) += (t[1] - t[0]) as f64 * self.period * 1e-9;
            }
        }
        Ok((si_now, dt))
    }

    /// Read the state of trajectories `b0..b1` back into `ens`.
    fn read_back<T: GpuReal>(
        &self,
        ens: &mut Ensemble<T>,
        b0: usize,
        b1: usize,
        st_buf: &wgpu::Buffer,
        si: (&wgpu::Buffer, &wgpu::Buffer, u64),
    ) -> Result<()>
    where
        Traj<T>: bytemuck::Pod,
        State<T>: bytemuck::Pod,
    {
        let (ctx, dev, opt) = (self.ctx, &self.ctx.device, self.opt);
        let (si_buf, si_stage, si_len) = si;
        let st_bytes = std::mem::size_of_val(&ens.state[b0..b1]) as u64;
        let st_stage = staging(dev, "state staging", st_bytes);
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
        enc.copy_buffer_to_buffer(st_buf, 0, &st_stage, 0, st_bytes);
        enc.copy_buffer_to_buffer(si_buf, 0, si_stage, 0, si_len);
        ctx.queue.submit([enc.finish()]);
        let st_now: Vec<State<T>> = bytemuck::pod_collect_to_vec(&ctx.read(&st_stage, opt.timeout)?);
        let si_now: Vec<StateInts> = bytemuck::pod_collect_to_vec(&ctx.read(si_stage, opt.timeout)?);
        ens.state[b0..b1].copy_from_slice(&st_now);
        ens.state_ints[b0..b1].copy_from_slice(&si_now);
        Ok(())
    }
}

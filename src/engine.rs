//! Where the reduced-model ensembles run: the CPU mirror of the kernel (rayon) or the GPU
//! (wgpu), chosen once by a command and passed to the sweep's runner and to `identify`.

use crate::gpu::ensemble::GpuOptions;
use crate::gpu::GpuContext;

/// Where the ensembles run.
pub enum Engine {
    /// rayon over the CPU kernel.
    Cpu,
    /// A GPU adapter.
    Gpu(Box<GpuContext>, GpuOptions),
}

impl Engine {
    /// "cpu" or "gpu".
    pub fn name(&self) -> &'static str {
        match self {
            Engine::Cpu => "cpu",
            Engine::Gpu(..) => "gpu",
        }
    }

    /// The adapter's description, or the CPU's threads.
    pub fn describe(&self) -> String {
        match self {
            Engine::Cpu => format!("cpu ({} threads)", rayon::current_num_threads()),
            Engine::Gpu(ctx, _) => ctx.describe(),
        }
    }
}

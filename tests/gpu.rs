//! GPU backend (the kernel's device-less checks, naga, twins, layouts and the exact-float SPIR-V,
//! are in `tests/kernel.rs`). On an adapter (lavapipe in CI, `ROTORSWEEP_GPU=require`): the smoke
//! kernel; the reduced kernel against its f32 mirror, bit
//! for bit on a CPU adapter, for 64 random points through closure-line transitions, independent
//! of workgroup size, chunk length, batch split and 2-D grids; the f64 kernel against the CPU f64
//! reduced model. With `ROTORSWEEP_GPU=off`, or in `auto` on a Linux machine without any Vulkan
//! driver, the device tests skip, each with a `SKIPPED` line on stderr (tests/common/skip.rs).

use crate::common::case_options as options;
use rotorsweep::gpu::ensemble::{advance_gpu, GpuOptions};
use rotorsweep::gpu::pipeline::{shader_path, ShaderPath};
use rotorsweep::gpu::{smoke_cpu, GpuContext, Policy};
use rotorsweep::model::Rotor;
use rotorsweep::reduced::basis::{build, Basis, Truncation};
use rotorsweep::reduced::ensemble::Ensemble;
use rotorsweep::reduced::kernel::{self, Real, State};
use rotorsweep::reduced::prepare::CaseOptions;
use rotorsweep::reduced::Precision;
use std::mem::size_of;

/// lavapipe compiles the kernel at its first dispatch; LLVM's optimization passes take minutes on
/// it, so the tests ask for none (`GALLIVM_PERF=nopt`, unless set): the arithmetic, and so the
/// comparison with the mirror, is the same, only slower to run. Real GPUs ignore it.
pub fn lavapipe_fast_compile() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("GALLIVM_PERF").is_none() {
            std::env::set_var("GALLIVM_PERF", "nopt");
        }
    });
}

fn context() -> GpuContext {
    lavapipe_fast_compile();
    let policy = Policy::from_env().unwrap();
    match GpuContext::new().unwrap() {
        Some(c) => c,
        None => {
            panic!("no GPU adapter found (policy {policy:?}); install a Vulkan driver, e.g. mesa-vulkan-drivers, or set ROTORSWEEP_GPU=off")
        }
    }
}

#[test]
fn smoke_kernel_matches_cpu() {
    if crate::common::skip::gpu() {
        return;
    }
    let ctx = context();
    eprintln!("gpu smoke on {}", ctx.describe());
    let x: Vec<f32> = (0..1000).map(|i| (i as f32) * 0.37 - 150.0).collect();
    let got = ctx.smoke(&x).unwrap();
    let want = smoke_cpu(&x);
    assert_eq!(got.len(), want.len());
    // Software adapters compute exactly the mirror's f32 operations; real GPUs may contract
    // a·b + c into one FMA (one rounding less), which differs by at most 1 ulp.
    let cpu_adapter = ctx.info.device_type == wgpu::DeviceType::Cpu;
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        let ulps = (g.to_bits() as i64 - w.to_bits() as i64).abs();
        if cpu_adapter {
            assert_eq!(g.to_bits(), w.to_bits(), "element {i}: gpu {g} cpu {w}");
        } else {
            assert!(ulps <= 1, "element {i}: gpu {g} cpu {w} ({ulps} ulp)");
        }
    }
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// `n` random points of the default rig: ψ, both depths (a/D 0.05–0.35), disc eccentricity
/// (×0.5–2), P and D gain scales (±30 %).
fn random_points(n: usize, seed: u64, tolerance: f64) -> (Basis, Vec<Rotor>, Vec<CaseOptions>) {
    let base = Rotor::default_rig();
    let basis = build(&base, 512, Truncation::StepLimit).unwrap();
    let mut g = Lcg(seed);
    let (mut rotors, mut opts) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let mut spec = base.spec.clone();
        let psi = g.range(0.0, 360.0);
        spec.cracks[1].angle = spec.cracks[0].angle + psi.to_radians();
        for c in spec.cracks.iter_mut() {
            let d = base.element_diameter[c.element - 1];
            c.depth = g.range(0.05, 0.35) * d;
        }
        for d in spec.discs.iter_mut() {
            d.eccentricity *= g.range(0.5, 2.0);
        }
        rotors.push(Rotor::new(spec).unwrap());
        opts.push(options(g.range(0.7, 1.3), g.range(0.7, 1.3), tolerance));
    }
    (basis, rotors, opts)
}

fn state_bits<T: Real + bytemuck::Pod>(s: &[State<T>]) -> Vec<u8>
where
    State<T>: bytemuck::Pod,
{
    bytemuck::cast_slice(s).to_vec()
}

/// square root, no FMA unit of its own to contract with) running the exact-float SPIR-V, in
/// which every float operation is `NoContraction`. Hardware divides and takes square roots to
/// within a few ulp only (Vulkan allows 2.5 ulp), so there the comparison has a tolerance.
fn bit_exact(ctx: &GpuContext) -> bool {
    ctx.info.device_type == wgpu::DeviceType::Cpu && shader_path(ctx).unwrap() == ShaderPath::ExactSpirv
}

/// Run every trajectory of `ens` for `steps` steps on the CPU kernel.
fn on_cpu<T: Real>(ens: &mut Ensemble<T>, steps: u32) {
    let lay = ens.shared.layout;
    for i in 0..ens.len() {
        kernel::advance(&lay, &ens.data, &ens.traj[i], &ens.ints[i], &mut ens.state[i], &mut ens.state_ints[i], steps);
    }
}

/// Compare a GPU ensemble with the CPU kernel's after the same steps: bit for bit where
/// [`bit_exact`], else the modal state within `tol` of its size.
fn compare<T: Real + bytemuck::Pod>(name: &str, gpu: &Ensemble<T>, cpu: &Ensemble<T>, steps: u32, exact: bool, tol: f64)
where
    State<T>: bytemuck::Pod,
{
    for i in 0..gpu.len() {
        let want = cpu.state_ints[i].steps;
        assert!(want <= steps);
        assert_eq!(gpu.state_ints[i].steps, want, "{name}: point {i} took {} steps, the CPU kernel {want}", gpu.state_ints[i].steps);
        if exact {
            assert_eq!(bytemuck::bytes_of(&gpu.state_ints[i]), bytemuck::bytes_of(&cpu.state_ints[i]), "{name}: point {i} integer state");
            assert!(
                bytemuck::bytes_of(&gpu.state[i]) == bytemuck::bytes_of(&cpu.state[i]),
                "{name}: point {i}: GPU state differs from the CPU kernel"
            );
        } else {
            let scale = cpu.state[i].eta.iter().fold(0f64, |m, x| m.max(x.to_f64().abs()));
            for (a, b) in gpu.state[i].eta.iter().zip(&cpu.state[i].eta) {
                let (a, b) = (a.to_f64(), b.to_f64());
                assert!((a - b).abs() <= tol * scale, "{name}: point {i}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn reduced_kernel_matches_f32_mirror_and_is_invariant() {
    if crate::common::skip::gpu() {
        return;
    }
    // 64 random points (ψ, depths a/D 0.05–0.35, unbalance, gains ±30 %), 2048 steps: 4
    // revolutions at 512 steps/rev, every crack breathing four times, its closure line moving
    // through open, partly open and closed. The GPU against the f32 mirror, bit for bit on lavapipe; and
    // 256 steps with other workgroup sizes, chunk lengths, batch splits and forced 2-D grids,
    // which must give the same bits as each other on any adapter.
    let ctx = context();
    let exact = bit_exact(&ctx);
    eprintln!("reduced kernel on {} (bit-exact comparison: {exact})", ctx.describe());
    let (basis, rotors, mut opts) = random_points(64, 7, 1e-5);
    // Every point records by its fourth revolution (at most 3 in transient, 1 recorded: done by
    // step 2048): the recording branch, the decimated orbit and the finished state are compared
    // too. (Run settings are per ensemble.)
    for o in opts.iter_mut() {
        (o.min_revs, o.max_revs, o.record_revs) = (1, 3, 1);
    }
    let long_steps = 2048;
    let mut long = Ensemble::<f32>::new(&basis, &rotors, &opts).unwrap();
    on_cpu(&mut long, long_steps);
    let updates: u32 = long.state_ints.iter().map(|s| s.updates).min().unwrap();
    assert!(updates > 400, "every trajectory's closure line moves in over a quarter of its steps (fewest: {updates})");
    for (i, s) in long.state_ints.iter().enumerate() {
        assert_eq!(s.phase, rotorsweep::reduced::kernel::PHASE_DONE, "point {i}: phase {} after {} steps", s.phase, s.steps);
        assert!(s.steps >= 3 * 512, "point {i}: at least 2 revolutions before recording, 1 recorded ({} steps)", s.steps);
        assert!(long.state[i].orbit[0].iter().all(|x| *x != 0.0), "point {i}: its orbit is recorded");
    }
    let mut short = Ensemble::<f32>::new(&basis, &rotors, &opts).unwrap();
    on_cpu(&mut short, 256);
    let state_size = size_of::<State<f32>>() as u64;
    let configs = [
        ("workgroup 64, one chunk", long_steps, GpuOptions { chunk_steps: Some(long_steps), ..Default::default() }),
        (
            "workgroup 64, chunks of 100, batches of 5, 2-D grid",
            256,
            GpuOptions {
                chunk_steps: Some(100),
                max_binding_bytes: Some(5 * state_size),
                max_groups_per_dim: Some(1),
                ..Default::default()
            },
        ),
        (
            "workgroup 8, chunks of 70, 2-D grid",
            256,
            GpuOptions { workgroup: 8, chunk_steps: Some(70), max_groups_per_dim: Some(3), ..Default::default() },
        ),
    ];
    let mut first_short: Option<Vec<u8>> = None;
    for (name, steps, o) in configs {
        let mut g = Ensemble::<f32>::new(&basis, &rotors, &opts).unwrap();
        g.max_steps = steps as u64;
        let t0 = std::time::Instant::now();
        let stats = advance_gpu(&ctx, &mut g, &o).unwrap();
        eprintln!("{name}: {stats:?}, {:.1} s", t0.elapsed().as_secs_f64());
        assert_eq!(stats.shader, Some(shader_path(&ctx).unwrap()));
        // Off a bit-exact adapter: the f32 mirror's own rounding noise over these steps is far
        // below 1e-4 of the state (the f32 mirror tracks f64 to 1e-3 on 1X over whole runs).
        compare(name, &g, if steps == long_steps { &long } else { &short }, steps, exact, 1e-4);
        if steps == 256 {
            // Invariance on one adapter: the 256-step configurations bit-identical to each other.
            let got = state_bits(&g.state);
            match &first_short {
                None => first_short = Some(got),
                Some(f) => assert!(f == &got, "{name}: result depends on workgroup, chunk or batch"),
            }
        }
    }
}

/// Relative deviation of 1X and 2X of every displacement channel (largest), with the harmonic
/// floor of the reduced-model criterion: below 5 % of the channel's 1X, relative to 1X.
fn worst_1x_2x(a: &rotorsweep::reduced::ReducedRun, b: &rotorsweep::reduced::ReducedRun) -> f64 {
    let mut w: f64 = 0.0;
    for (ca, cb) in a.displacement.iter().zip(&b.displacement) {
        let one = cb.harmonics[1].amplitude;
        for k in [1, 2] {
            let (x, y) = (ca.harmonics[k].amplitude, cb.harmonics[k].amplitude);
            let denom = if y < 0.05 * one { one } else { y };
            w = w.max((x - y).abs() / denom);
        }
    }
    w
}

#[test]
fn gpu_f32_and_f64_match_the_cpu_f64_reduced_model() {
    if crate::common::skip::gpu() {
        return;
    }
    // 8 random points spanning ψ, depth and gains. On hardware: the steady state, 1X and 2X of
    // every displacement channel within 1e-3 relative of the CPU f64 reduced model (the f32
    // mirror's own deviation from f64 is ≤ 1e-3 on 1X/2X, tests/reduced.rs). On a bit-exact
    // adapter (lavapipe) the f64 kernel runs 1024 steps and must equal the CPU f64 reduced
    // model bit for bit (a steady state is 30+ revolutions, about 10 min of lavapipe per
    // precision); the f32 kernel's steady state is checked there end to end, records identical
    // to the CPU backend's and within 1e-3 of f64, by `run_smoke_on_the_gpu_backend_…`
    // (tests/sweep.rs), and its steps bit for bit by `reduced_kernel_matches_f32_mirror_…`.
    let ctx = context();
    let (basis, rotors, mut opts) = random_points(8, 11, 1e-5);
    if bit_exact(&ctx) {
        // Every point records its second revolution and finishes at step 1024 (run settings are
        // per ensemble): recording and orbit compared too.
        for o in opts.iter_mut() {
            (o.min_revs, o.max_revs, o.record_revs) = (1, 1, 1);
        }
        if !ctx.has_f64() {
            eprintln!("{} has no SHADER_F64: the f64 kernel is not checked here", ctx.info.name);
            return;
        }
        let steps = 1024;
        let mut cpu = Ensemble::<f64>::new(&basis, &rotors, &opts).unwrap();
        on_cpu(&mut cpu, steps);
        let mut g = Ensemble::<f64>::new(&basis, &rotors, &opts).unwrap();
        g.max_steps = steps as u64;
        let stats = advance_gpu(&ctx, &mut g, &GpuOptions::default()).unwrap();
        eprintln!("f64 kernel, {steps} steps: {stats:?}");
        compare("f64 kernel", &g, &cpu, steps, true, 0.0);
        return;
    }
    let mut reference = Ensemble::<f64>::new(&basis, &rotors, &opts).unwrap();
    reference.advance_cpu(4096);
    let n = rotors.len();
    let mut g32 = Ensemble::<f32>::new(&basis, &rotors, &opts).unwrap();
    advance_gpu(&ctx, &mut g32, &GpuOptions::default()).unwrap();
    let mut runs = vec![("f32", (0..n).map(|i| g32.result(i, &rotors[i], &basis, &opts[i], Precision::F32, 0.0, 0.0)).collect::<Vec<_>>())];
    if ctx.has_f64() {
        let mut g64 = Ensemble::<f64>::new(&basis, &rotors, &opts).unwrap();
        advance_gpu(&ctx, &mut g64, &GpuOptions::default()).unwrap();
        runs.push(("f64", (0..n).map(|i| g64.result(i, &rotors[i], &basis, &opts[i], Precision::F64, 0.0, 0.0)).collect()));
    } else {
        eprintln!("{} has no SHADER_F64: the f64 kernel is not checked here", ctx.info.name);
    }
    for (name, rs) in &runs {
        for (i, r) in rs.iter().enumerate() {
            let want = reference.result(i, &rotors[i], &basis, &opts[i], Precision::F64, 0.0, 0.0);
            assert_eq!(r.status(), want.status(), "{name} point {i}");
            let w = worst_1x_2x(r, &want);
            eprintln!("{name} point {i}: worst 1X/2X deviation {w:.2e}");
            assert!(w <= 1e-3, "{name} point {i}: 1X/2X off by {w:.2e} (tolerance 1e-3)");
        }
    }
}

#[test]
fn kernel_twins_agree_on_the_motion_floor_and_the_touchdown_at_the_magnet() {
    if crate::common::skip::gpu() {
        return;
    }
    // Issue 21's two kernel branches, GPU against the f32 mirror (bit for bit on lavapipe): the
    // default rig without gravity at ψ = 90°, whose axial and torsional channels carry only
    // rounding (judged against the largest channel: `Real::MOTION_FLOOR`), and the same with
    // 0.1 m of eccentricity on both discs, whose MB2 journal reaches the magnet (touchdown flag
    // set before the stop). 7 revolutions at 512 steps/rev: the nominal point goes steady and
    // records, the other stops in its first revolution.
    let ctx = context();
    let exact = bit_exact(&ctx);
    let mut spec = Rotor::default_rig().spec;
    spec.gravity = 0.0;
    spec.cracks[1].angle = spec.cracks[0].angle + 90f64.to_radians();
    let nominal = Rotor::new(spec.clone()).unwrap();
    for d in &mut spec.discs {
        d.eccentricity = 0.1;
    }
    let thrown = Rotor::new(spec).unwrap();
    let basis = build(&nominal, 512, Truncation::StepLimit).unwrap();
    let rotors = vec![nominal, thrown];
    let mut o = options(1.0, 1.0, 1e-6);
    (o.min_revs, o.max_revs, o.record_revs) = (1, 6, 1);
    let opts = vec![o.clone(), o];
    let steps = 7 * 512;
    let mut cpu = Ensemble::<f32>::new(&basis, &rotors, &opts).unwrap();
    on_cpu(&mut cpu, steps);
    let (a, b) = (&cpu.state_ints[0], &cpu.state_ints[1]);
    assert_eq!((a.steady, a.phase), (1, kernel::PHASE_DONE), "the gravity-free point goes steady: {a:?}");
    assert!(a.revs < 6, "steady before the revolution limit: {a:?}");
    assert_eq!(b.fail_code, kernel::FAIL_GAP, "{b:?}");
    assert_eq!(b.flags & (kernel::FLAG_TOUCHDOWN << 1), kernel::FLAG_TOUCHDOWN << 1, "MB2 flagged: {b:?}");
    let mut g = Ensemble::<f32>::new(&basis, &rotors, &opts).unwrap();
    g.max_steps = steps as u64;
    advance_gpu(&ctx, &mut g, &GpuOptions { chunk_steps: Some(steps), ..Default::default() }).unwrap();
    compare("motion floor and touchdown", &g, &cpu, steps, exact, 1e-4);
    for i in 0..2 {
        assert_eq!(g.state_ints[i].flags, cpu.state_ints[i].flags, "point {i}: flags");
        assert_eq!(g.state_ints[i].steady, cpu.state_ints[i].steady, "point {i}: steady");
    }
}

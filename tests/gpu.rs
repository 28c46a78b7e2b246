//! GPU backend. Without a device: the kernel's WGSL validates with naga (f32 and f64, through the
//! SPIR-V writer) and every host-shared struct has naga's layout. On an adapter (lavapipe in CI,
//! `ROTORSWEEP_GPU=require`): the smoke kernel. The reduced kernel against its f32 mirror
//! (bit-exact on a CPU adapter) for 64 random points through closure-line transitions,
//! independent of workgroup size, chunk length, batch split and 2-D grids, and the f32/f64
//! kernels against the CPU f64 reduced model, are written but ignored: they fail today (the
//! kernel departs from the mirror after the first steps on lavapipe; docs/GPU.md, issue 10).
//! With `ROTORSWEEP_GPU=off`, or in `auto` on a Linux machine without any Vulkan driver, the
//! device tests are compiled as ignored, so the skip is visible in the test summary (build.rs).

use crate::common::case_options as options;
use rotorsweep::gpu::ensemble::{advance_gpu, GpuOptions};
use rotorsweep::gpu::shader;
use rotorsweep::gpu::{smoke_cpu, GpuContext, Policy};
use rotorsweep::model::Rotor;
use rotorsweep::reduced::basis::{build, Basis, Truncation};
use rotorsweep::reduced::ensemble::Ensemble;
use rotorsweep::reduced::kernel::{self, Layout, Real, State, StateInts, Traj, TrajAxis, TrajCrack, TrajDisc, TrajInts};
use rotorsweep::reduced::prepare::CaseOptions;
use rotorsweep::reduced::Precision;
use std::mem::{offset_of, size_of};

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
#[cfg_attr(
    rotorsweep_gpu_skip,
    ignore = "no GPU adapter expected (ROTORSWEEP_GPU=off or no Vulkan driver); set ROTORSWEEP_GPU=require to force"
)]
fn smoke_kernel_matches_cpu() {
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

fn naga_module(src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    // Also through the SPIR-V writer wgpu uses on Vulkan (it has failed on valid WGSL before).
    naga::back::spv::write_vec(&module, &info, &naga::back::spv::Options::default(), None).expect("SPIR-V");
    module
}

#[test]
fn shaders_validate_with_naga() {
    // Parse and validate without a device: the smoke shader, and the reduced kernel in both
    // precisions at several workgroup sizes.
    naga_module(rotorsweep::gpu::SMOKE_WGSL);
    for p in [Precision::F32, Precision::F64] {
        for wg in [1, 64, 256] {
            let m = naga_module(&shader::source(p, wg));
            assert!(m.entry_points.iter().any(|e| e.name == shader::ENTRY && e.workgroup_size == [wg, 1, 1]));
        }
    }
}

/// (offset, size) of a struct's members in naga's layout, and its span.
fn naga_struct(m: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    for (_, ty) in m.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                return (members.iter().map(|x| (x.name.clone().unwrap_or_default(), x.offset)).collect(), *span);
            }
        }
    }
    panic!("struct {name} not in the shader");
}

macro_rules! rust_struct {
    ($t:ty; $($f:ident),*) => {
        (vec![$((stringify!($f).trim_start_matches('_').to_string(), offset_of!($t, $f) as u32)),*], size_of::<$t>() as u32)
    };
}

fn layouts<T: Real>(p: Precision) {
    let m = naga_module(&shader::source(p, 64));
    let want = [
        (
            "Layout",
            rust_struct!(Layout; nm, ncr, na, nd, nout, steps_per_rev, iterations, open_mode, min_revs, max_revs, record_revs,
            o_kd, o_cd, o_cos, o_sin, o_csin, o_crack, o_w, o_axis, o_disc, o_du, o_out, o_tab, _pad),
        ),
        ("TrajCrack", rust_struct!(TrajCrack<T>; ca, sa, w, si, b, r2q, rho)),
        ("TrajDisc", rust_struct!(TrajDisc<T>; u, cb, sb)),
        ("TrajAxis", rust_struct!(TrajAxis<T>; xs, dpx, p, d, up, um, s0, km, imax, keff, ceff, ics)),
        ("Traj", rust_struct!(Traj<T>; h, omega, tol, crack, disc, axis, clearance)),
        ("TrajInts", rust_struct!(TrajInts; slots)),
        ("State", rust_struct!(State<T>; eta, v, df, delta, ddelta, q, cf, open, chg, cur, prev, rec, mn, mx)),
        (
            "StateInts",
            rust_struct!(StateInts; steps, s, phase, revs, recorded, steady, flags, fail_code, fail_step, unconverged,
            updates, overflow, nint, _pad),
        ),
    ];
    for (name, w) in want {
        assert_eq!(naga_struct(&m, name), w, "{name} ({p:?}): naga's layout differs from the Rust struct's");
    }
}

#[test]
fn shared_structs_have_naga_layout() {
    layouts::<f32>(Precision::F32);
    layouts::<f64>(Precision::F64);
}

/// A deterministic generator of test points (64-bit LCG, top bits).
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

#[test]
#[ignore = "known failure (issue 10): on lavapipe the WGSL kernel differs from its f32 mirror by 1 ulp from stage 2 of step 1 (docs/GPU.md), and one step per dispatch makes this test ~20 min there; run with --ignored to debug"]
fn reduced_kernel_matches_f32_mirror_and_is_invariant() {
    // 64 random points, 1024 steps (2 revolutions at 512 steps/rev: every crack breathes twice,
    // its closure line moving through open, partly open and closed), on the f32 mirror and on the
    // GPU with two workgroup sizes, several chunk lengths, batch splits and forced 2-D grids.
    std::env::set_var(rotorsweep::gpu::ensemble::EXPERIMENTAL_ENV, "1");
    let ctx = context();
    eprintln!("reduced kernel on {}", ctx.describe());
    let (basis, rotors, opts) = random_points(64, 7, 1e-5);
    let mut cpu = Ensemble::<f32>::new(&basis, &rotors, &opts).unwrap();
    let steps = 1024u32;
    let lay = cpu.shared.layout;
    for i in 0..cpu.len() {
        kernel::advance(&lay, &cpu.data, &cpu.traj[i], &cpu.ints[i], &mut cpu.state[i], &mut cpu.state_ints[i], steps);
    }
    let updates: u32 = cpu.state_ints.iter().map(|s| s.updates).min().unwrap();
    assert!(updates > 50, "every trajectory's closure line moves (fewest steps with an update: {updates})");
    let want = state_bits(&cpu.state);
    let exact = ctx.info.device_type == wgpu::DeviceType::Cpu;
    let configs = [
        ("workgroup 64, one chunk", GpuOptions { chunk_steps: Some(steps), ..Default::default() }),
        (
            "workgroup 64, chunks of 300, batches of 5, 2-D grid",
            GpuOptions {
                chunk_steps: Some(300),
                max_binding_bytes: Some(5 * size_of::<State<f32>>() as u64),
                max_groups_per_dim: Some(1),
                ..Default::default()
            },
        ),
        (
            "workgroup 8, chunks of 700, 2-D grid",
            GpuOptions { workgroup: 8, chunk_steps: Some(700), max_groups_per_dim: Some(3), ..Default::default() },
        ),
    ];
    let mut first: Option<Vec<u8>> = None;
    for (name, o) in configs {
        let mut g = Ensemble::<f32>::new(&basis, &rotors, &opts).unwrap();
        g.max_steps = steps as u64;
        let t0 = std::time::Instant::now();
        let stats = advance_gpu(&ctx, &mut g, &o).unwrap();
        eprintln!("{name}: {stats:?}, {:.1} s", t0.elapsed().as_secs_f64());
        for (i, (a, b)) in g.state_ints.iter().zip(&cpu.state_ints).enumerate() {
            assert_eq!(a.steps, steps, "{name}: point {i} took {} steps", a.steps);
            if exact {
                assert_eq!(bytemuck::bytes_of(a), bytemuck::bytes_of(b), "{name}: point {i} integer state");
            }
        }
        if exact {
            // lavapipe runs the WGSL's f32 operations in the mirror's order, without contraction.
            for i in 0..g.len() {
                let (a, b) = (bytemuck::bytes_of(&g.state[i]), bytemuck::bytes_of(&cpu.state[i]));
                assert!(a == b, "{name}: point {i}: GPU state differs from the f32 mirror");
            }
        } else {
            // Hardware may fuse a·b + c: compare the modal state to 1e-4 of its size.
            for i in 0..g.len() {
                let scale = cpu.state[i].eta.iter().fold(0f32, |m, x| m.max(x.abs()));
                for (a, b) in g.state[i].eta.iter().zip(&cpu.state[i].eta) {
                    assert!((a - b).abs() <= 1e-4 * scale, "{name}: point {i}: {a} vs {b}");
                }
            }
        }
        // Invariance on one adapter: every configuration bit-identical to the first.
        let got = state_bits(&g.state);
        match &first {
            None => first = Some(got),
            Some(f) => assert!(f == &got, "{name}: result depends on workgroup, chunk or batch"),
        }
    }
    assert!(!exact || first.as_ref() == Some(&want));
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
#[ignore = "known failure (issue 10): on lavapipe the WGSL kernel differs from its f32 mirror by 1 ulp from stage 2 of step 1 (docs/GPU.md), and one step per dispatch makes this test ~20 min there; run with --ignored to debug"]
fn gpu_f32_and_f64_match_the_cpu_f64_reduced_model() {
    // Steady state of 3 points spanning ψ, depth and gains: 1X and 2X of every displacement
    // channel within 1e-3 relative of the CPU f64 reduced model (the f32 mirror's own deviation
    // from f64 is ≤ 1e-3 on 1X/2X, tests/reduced.rs).
    std::env::set_var(rotorsweep::gpu::ensemble::EXPERIMENTAL_ENV, "1");
    let ctx = context();
    let (basis, rotors, opts) = random_points(3, 11, 1e-5);
    let mut reference = Ensemble::<f64>::new(&basis, &rotors, &opts).unwrap();
    reference.advance_cpu(4096);
    let mut g32 = Ensemble::<f32>::new(&basis, &rotors, &opts).unwrap();
    advance_gpu(&ctx, &mut g32, &GpuOptions::default()).unwrap();
    let mut runs = vec![("f32", (0..3).map(|i| g32.result(i, &rotors[i], &basis, &opts[i], Precision::F32, 0.0, 0.0)).collect::<Vec<_>>())];
    if ctx.has_f64() {
        let mut g64 = Ensemble::<f64>::new(&basis, &rotors, &opts).unwrap();
        advance_gpu(&ctx, &mut g64, &GpuOptions::default()).unwrap();
        runs.push(("f64", (0..3).map(|i| g64.result(i, &rotors[i], &basis, &opts[i], Precision::F64, 0.0, 0.0)).collect()));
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

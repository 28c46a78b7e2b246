//! GPU backend. Without a device: the kernel's WGSL validates with naga (f32 and f64, through the
//! SPIR-V writer), every host-shared struct has naga's layout, and the exact-float SPIR-V has a
//! `NoContraction` on every float operation and parses back. On an adapter (lavapipe in CI,
//! `ROTORSWEEP_GPU=require`): the smoke kernel; the reduced kernel against its f32 mirror, bit
//! for bit on a CPU adapter, for 64 random points through closure-line transitions, independent
//! of workgroup size, chunk length, batch split and 2-D grids; the f64 kernel against the CPU f64
//! reduced model. With `ROTORSWEEP_GPU=off`, or in `auto` on a Linux machine without any Vulkan
//! driver, the device tests skip, each with a `SKIPPED` line on stderr (tests/common/skip.rs).

use crate::common::case_options as options;
use rotorsweep::gpu::ensemble::{advance_gpu, shader_path, GpuOptions, ShaderPath};
use rotorsweep::gpu::{shader, spirv};
use rotorsweep::gpu::{smoke_cpu, GpuContext, Policy};
use rotorsweep::model::Rotor;
use rotorsweep::reduced::basis::{build, Basis, Truncation};
use rotorsweep::reduced::ensemble::Ensemble;
use rotorsweep::reduced::kernel::{self, Control, Layout, Real, State, StateInts, Traj, TrajAxis, TrajCrack, TrajDisc, TrajInts};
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

/// Top-level function names of a WGSL or Rust source, in order (lines `fn name`, `pub fn name` or
/// `pub const fn name`).
fn fn_names(src: &str) -> Vec<String> {
    src.lines()
        .filter_map(|l| l.strip_prefix("pub fn ").or_else(|| l.strip_prefix("pub const fn ")).or_else(|| l.strip_prefix("fn ")))
        .map(|l| l.split(['(', '<']).next().unwrap_or_default().to_string())
        .collect()
}

#[test]
fn every_kernel_function_has_a_same_named_twin() {
    // One Rust file per WGSL piece (`src/reduced/kernel/<piece>.rs`), the same functions in the
    // same order, except the ones with a stated reason (in the files' headers).
    let only_wgsl = [("closure", "csin_at"), ("advance", "advance_main")];
    let only_rust = [("advance", "settle")];
    let mut pieces = Vec::new();
    for (piece, wgsl) in shader::PIECES {
        let stem = piece.trim_end_matches(".wgsl");
        let path = format!("{}/src/reduced/kernel/{stem}.rs", env!("CARGO_MANIFEST_DIR"));
        let rust = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{piece} has no Rust twin {path}: {e}"));
        let w: Vec<String> = fn_names(wgsl).into_iter().filter(|f| !only_wgsl.contains(&(stem, f.as_str()))).collect();
        let r: Vec<String> = fn_names(&rust).into_iter().filter(|f| !only_rust.contains(&(stem, f.as_str()))).collect();
        assert_eq!(w, r, "{piece} and {stem}.rs: not the same functions in the same order");
        pieces.extend(fn_names(wgsl));
    }
    // The names read from the text are naga's: every function of the module is a piece's or
    // generated by the prelude (whose twins are the definitions it is written from).
    let m = naga_module(&shader::source(Precision::F32, 64));
    let mut in_module: Vec<String> = m.functions.iter().filter_map(|(_, f)| f.name.clone()).collect();
    in_module.extend(m.entry_points.iter().map(|e| e.name.clone()));
    let mut in_text = pieces;
    in_text.extend(shader::generated_functions());
    in_module.sort();
    in_text.sort();
    assert_eq!(in_module, in_text);
}

#[test]
fn generated_offsets_are_the_layouts() {
    // The prelude's offset functions against `Layout` on a layout with every count distinct: the
    // WGSL expression, evaluated here by substitution, equals the Rust offset.
    let lay = Layout {
        nm: 11,
        ncr: 2,
        na: 3,
        nd: 5,
        o_crack: [1000, 7000],
        o_w: 20000,
        o_axis: 30000,
        o_out: 40000,
        o_v: 50000,
        ..Default::default()
    };
    let eval = |e: &str, idx: &[(&str, usize)]| -> usize {
        let mut e = e.replace("lay.o_crack[k]", &lay.o_crack[idx.iter().find(|p| p.0 == "k").map_or(0, |p| p.1)].to_string());
        for (f, v) in [
            ("lay.nm", lay.nm),
            ("lay.nd", lay.nd),
            ("lay.na", lay.na),
            ("lay.ncr", lay.ncr),
            ("lay.o_axis", lay.o_axis),
            ("lay.o_out", lay.o_out),
            ("lay.o_w", lay.o_w),
            ("lay.o_v", lay.o_v),
        ] {
            e = e.replace(f, &v.to_string());
        }
        e = e.replace("axis_stride()", &lay.axis_stride().to_string()).replace("out_stride()", &lay.out_stride().to_string());
        for (n, v) in idx {
            e = e.replace(&format!("{n} *"), &format!("{v} *")).replace(&format!("* {n})"), &format!("* {v})"));
        }
        arith(&e.replace('u', ""))
    };
    let src = shader::offsets();
    let body = |name: &str| -> String {
        let l = src.lines().find(|l| l.starts_with(&format!("fn {name}("))).unwrap_or_else(|| panic!("{name} not generated"));
        l.split("return ").nth(1).unwrap().trim_end_matches("; }").to_string()
    };
    for k in 0..2 {
        let o = lay.crack(k);
        for (name, want) in [("y", o.y), ("ys", o.ys), ("yu", o.yu), ("ya", o.ya), ("pm", o.pm), ("pd", o.pd), ("h", o.h)] {
            assert_eq!(eval(&body(&format!("crack_{name}")), &[("k", k)]), want, "crack_{name}({k})");
        }
    }
    for a in 0..6 {
        let o = lay.axis(a);
        for (name, want) in [("phi", o.phi), ("psi_basis", o.psi_basis), ("gu", o.gu), ("ga", o.ga), ("gc", o.gc), ("gl", o.gl)] {
            assert_eq!(eval(&body(&format!("axis_{name}")), &[("a", a)]), want, "axis_{name}({a})");
        }
        let o = lay.out(a);
        for (name, want) in [("phi", o.phi), ("gu", o.gu), ("ga", o.ga), ("gc", o.gc), ("gl", o.gl)] {
            assert_eq!(eval(&body(&format!("out_{name}")), &[("o", a)]), want, "out_{name}({a})");
        }
    }
    for (c, d, a, b) in [(0, 0, 0, 0), (1, 0, 2, 1), (0, 1, 1, 2), (1, 1, 2, 2)] {
        let idx = [("c", c), ("d", d), ("a", a), ("b", b)];
        assert_eq!(eval(&body("w_at"), &idx), lay.w(c, d, a, b));
        assert_eq!(eval(&body("v_at"), &idx), lay.v(c, d, a, b));
    }
}

/// Value of an integer expression of numbers, `+`, `*` and parentheses.
fn arith(e: &str) -> usize {
    fn sum(t: &[char], i: &mut usize) -> usize {
        let mut v = prod(t, i);
        while *i < t.len() && t[*i] == '+' {
            *i += 1;
            v += prod(t, i);
        }
        v
    }
    fn prod(t: &[char], i: &mut usize) -> usize {
        let mut v = atom(t, i);
        while *i < t.len() && t[*i] == '*' {
            *i += 1;
            v *= atom(t, i);
        }
        v
    }
    fn atom(t: &[char], i: &mut usize) -> usize {
        if t[*i] == '(' {
            *i += 1;
            let v = sum(t, i);
            *i += 1;
            return v;
        }
        let s = *i;
        while *i < t.len() && t[*i].is_ascii_digit() {
            *i += 1;
        }
        t[s..*i].iter().collect::<String>().parse().unwrap_or_else(|_| panic!("not a number at {s}: {t:?}"))
    }
    let t: Vec<char> = e.chars().filter(|c| !c.is_whitespace()).collect();
    let mut i = 0;
    let v = sum(&t, &mut i);
    assert_eq!(i, t.len(), "unparsed: {e}");
    v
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
            o_kd, o_cd, o_cos, o_sin, o_csin, o_crack, o_w, o_axis, o_disc, o_du, o_out, o_tab, orbit_every, n_slow, slow_revs, slow, o_v, _pad),
        ),
        ("TrajCrack", rust_struct!(TrajCrack<T>; ca, sa, w, si_factors, b, r2q, rho)),
        ("Control", rust_struct!(Control; first, count, n_steps, row)),
        ("TrajDisc", rust_struct!(TrajDisc<T>; u, cb, sb)),
        ("TrajAxis", rust_struct!(TrajAxis<T>; xs, dpx, p, d, up, um, s0, km, imax, keff, ceff, ics)),
        ("Traj", rust_struct!(Traj<T>; h, omega, tol, crack, disc, axis, clearance, restart)),
        ("TrajInts", rust_struct!(TrajInts; slots)),
        (
            "State",
            rust_struct!(State<T>; eta, v, df, delta, ddelta, q, cf, open, chg, cur, prev, rec, mn, mx, orbit, slow_start, rate_ref, delta_ref, restart_jump),
        ),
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

/// The SPIR-V opcodes `spirv::add_no_contraction` decorates (SPIR-V 1.6 §3.52.13: OpFNegate,
/// OpFAdd, OpFSub, OpFMul, OpFDiv, OpFRem, OpFMod, the vector/matrix products, OpDot), written
/// out here independently of the library's list.
const FLOAT_OPS: [u32; 14] = [127, 129, 131, 133, 136, 140, 141, 142, 143, 144, 145, 146, 147, 148];

/// (opcode, words) of every instruction of a SPIR-V module.
fn instructions(words: &[u32]) -> Vec<(u32, &[u32])> {
    let mut out = Vec::new();
    let mut at = 5;
    while at < words.len() {
        let n = (words[at] >> 16) as usize;
        assert!(n > 0 && at + n <= words.len(), "instruction at word {at}");
        out.push((words[at] & 0xffff, &words[at..at + n]));
        at += n;
    }
    out
}

#[test]
fn exact_spirv_marks_every_float_operation_no_contraction() {
    // Without a device: naga's SPIR-V of the kernel, and the exact-float module made from it,
    // which must differ only by one `OpDecorate %r NoContraction` (opcode 71, decoration 42) per
    // float arithmetic result, placed in the annotation section (before the first type), and
    // parse back with naga's SPIR-V front end.
    for p in [Precision::F32, Precision::F64] {
        let plain = spirv::spirv_of(&shader::source(p, 64), shader::ENTRY).unwrap();
        let (exact, n) = spirv::exact_kernel(p, 64).unwrap();
        let ops: Vec<u32> = instructions(&plain).iter().filter(|(op, _)| FLOAT_OPS.contains(op)).map(|(_, w)| w[2]).collect();
        assert!(ops.len() > 300, "{p:?}: the kernel has {} float operations", ops.len());
        assert_eq!(n, ops.len(), "{p:?}");
        assert_eq!(exact.len(), plain.len() + 3 * n, "{p:?}");
        let ins = instructions(&exact);
        let decorated: Vec<u32> = ins.iter().filter(|(op, w)| *op == 71 && w.len() == 3 && w[2] == 42).map(|(_, w)| w[1]).collect();
        assert_eq!(decorated, ops, "{p:?}: one NoContraction per float result, in order");
        // Not circular: every instruction that yields a float (scalar or vector) is either one of
        // the decorated operations or one that cannot round differently (loads, copies, selects,
        // constants, conversions, calls, and the GLSL.std.450 functions that are exact: FAbs 4,
        // Floor 8, Sqrt 31 (IEEE on a CPU adapter), FMin 37, FMax 40, FClamp 43, NMin 79, NMax 80).
        // A new naga lowering or a contracting instruction (Fma 50) fails here.
        let mut float_types: Vec<u32> = ins.iter().filter(|(op, _)| *op == 22).map(|(_, w)| w[1]).collect();
        let vectors: Vec<u32> = ins.iter().filter(|(op, w)| *op == 23 && float_types.contains(&w[2])).map(|(_, w)| w[1]).collect();
        float_types.extend(vectors);
        const EXACT: [u32; 16] = [1, 43, 44, 46, 55, 57, 61, 79, 80, 81, 82, 111, 112, 115, 124, 169];
        const EXACT_EXT: [u32; 8] = [4, 8, 31, 37, 40, 43, 79, 80];
        for (op, w) in &ins {
            // Declarations, names and decorations name ids in word 1, not a result type; a
            // function (54) names its return type there.
            let declares = matches!(op, 5 | 6 | 22 | 23 | 54 | 71 | 72);
            if declares || w.len() < 3 || !float_types.contains(&w[1]) || FLOAT_OPS.contains(op) {
                continue;
            }
            let ok = EXACT.contains(op) || *op == 245 || (*op == 12 && EXACT_EXT.contains(&w[4]));
            assert!(ok, "{p:?}: float-valued opcode {op} (words {w:?}) is neither decorated nor known exact");
        }
        let last_decoration = ins.iter().rposition(|(op, _)| *op == 71 || *op == 72).unwrap();
        let first_type = ins.iter().position(|(op, _)| (19..=39).contains(op)).unwrap();
        assert!(last_decoration < first_type, "{p:?}: decorations precede the types");
        naga::front::spv::parse_u8_slice(bytemuck::cast_slice(&exact), &Default::default())
            .unwrap_or_else(|e| panic!("{p:?}: the exact SPIR-V does not parse back: {e}"));
    }
    let mut garbage = vec![0x0723_0203, 0, 0, 0, 0, 5 << 16 | 129, 1, 2];
    assert!(spirv::add_no_contraction(&mut garbage).is_err(), "truncated instruction refused");
    assert!(spirv::add_no_contraction(&mut vec![1, 2, 3]).is_err(), "bad magic refused");
}

/// True when the GPU must reproduce the CPU kernel bit for bit: a CPU adapter (IEEE division and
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

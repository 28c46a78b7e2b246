//! wgpu smoke test. With `ROTORSWEEP_GPU=require` a missing adapter fails; with `off`, or in
//! `auto` on a Linux machine without any Vulkan driver, the test is compiled as ignored, so the
//! skip is visible in the test summary (see build.rs).

use rotorsweep::gpu::{smoke_cpu, GpuContext, Policy};

#[test]
#[cfg_attr(
    rotorsweep_gpu_skip,
    ignore = "no GPU adapter expected (ROTORSWEEP_GPU=off or no Vulkan driver); set ROTORSWEEP_GPU=require to force"
)]
fn smoke_kernel_matches_cpu() {
    let policy = Policy::from_env().unwrap();
    let ctx = match GpuContext::new().unwrap() {
        Some(c) => c,
        None => {
            panic!("no GPU adapter found (policy {policy:?}); install a Vulkan driver, e.g. mesa-vulkan-drivers, or set ROTORSWEEP_GPU=off")
        }
    };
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

#[test]
fn smoke_shader_validates_with_naga() {
    // Parse and validate without a device.
    let module = naga::front::wgsl::parse_str(rotorsweep::gpu::SMOKE_WGSL).expect("parses");
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .expect("validates");
}

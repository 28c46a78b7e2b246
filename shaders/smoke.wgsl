// Smoke kernel: proves that an adapter runs a compute shader and that readback works.
// Mirrored on the CPU by `rotorsweep::gpu::smoke_cpu` (keep in sync).
// out[i] = a * x[i] * x[i] + b, with a = 0.5 and b = 1.25 (exactly representable in f32).

@group(0) @binding(0) var<storage, read> x: array<f32>;
@group(0) @binding(1) var<storage, read_write> y: array<f32>;

@compute @workgroup_size(64)
fn smoke(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&x) {
        return;
    }
    y[i] = 0.5 * x[i] * x[i] + 1.25;
}

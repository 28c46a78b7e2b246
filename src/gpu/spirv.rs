//! The reduced kernel as SPIR-V in which every floating-point operation is exact: naga's SPIR-V
//! of `shaders/reduced/*.wgsl` with a `NoContraction` decoration added on the result of every
//! float arithmetic instruction, loaded with `create_shader_module_passthrough` where the adapter
//! has `PASSTHROUGH_SHADERS` (Vulkan).
//!
//! Why: WGSL says nothing about contraction, and naga writes no `NoContraction`, so a driver may
//! fuse `a·b + c` into one FMA (one rounding less) or apply inexact algebraic rewrites. Mesa's NIR
//! does (`a·b + a·c → a·(b + c)` and kin, the `~` patterns of `nir_opt_algebraic`): on lavapipe the
//! WGSL kernel differed from its f32 mirror by 1 ulp from stage 2 of the first step on, and the
//! trajectories then drifted apart (docs/GPU.md). SPIR-V's `NoContraction` makes each decorated
//! operation round as written — what the Rust mirror does — with no fusion or reassociation. On a
//! CPU adapter (lavapipe: IEEE division and square root) the kernel is then bit-identical to the
//! mirror (tested); hardware may still divide and take square roots to within 2.5 ulp (Vulkan's
//! precision rules), so there the tests compare with a tolerance.
//!
//! The SPIR-V is written with the options wgpu itself uses on Vulkan for a checked module
//! (bounds checks `Restrict` on indices and buffers, loops bounded), so the passthrough module is
//! the one wgpu would have built, plus the decorations.

use crate::error::{Error, Result};
use crate::reduced::Precision;

/// SPIR-V opcodes whose result is a float computed by rounding (the ones `NoContraction` applies
/// to): OpFNegate, OpFAdd, OpFSub, OpFMul, OpFDiv, OpFRem, OpFMod, OpVectorTimesScalar,
/// OpMatrixTimesScalar, OpVectorTimesMatrix, OpMatrixTimesVector, OpMatrixTimesMatrix,
/// OpOuterProduct, OpDot (SPIR-V 1.6 specification, §3.52.13).
const FLOAT_ARITHMETIC: [u32; 14] = [127, 129, 131, 133, 136, 140, 141, 142, 143, 144, 145, 146, 147, 148];

/// OpDecorate and the NoContraction decoration (SPIR-V §3.52.18, §3.20).
const OP_DECORATE: u32 = 71;
const NO_CONTRACTION: u32 = 42;

/// Opcodes that may precede the annotation section in a module's logical layout (SPIR-V §2.4):
/// OpCapability, OpExtension, OpExtInstImport, OpMemoryModel, OpEntryPoint, OpExecutionMode,
/// OpExecutionModeId, and the debug instructions OpSourceContinued, OpSource, OpSourceExtension,
/// OpName, OpMemberName, OpString, OpModuleProcessed, plus the annotations themselves
/// (OpDecorate, OpMemberDecorate, OpDecorationGroup, OpGroupDecorate, OpGroupMemberDecorate,
/// OpDecorateId, OpDecorateString, OpMemberDecorateString).
const BEFORE_TYPES: [u32; 22] = [17, 10, 11, 14, 15, 16, 331, 2, 3, 4, 5, 6, 7, 330, 71, 72, 73, 74, 75, 332, 5632, 5633];

/// Add `OpDecorate %r NoContraction` for the result `%r` of every float arithmetic instruction of
/// `words` (a whole SPIR-V module), at the end of the annotation section. Returns how many
/// results were decorated. An ill-formed module (bad magic, truncated instruction) is an error.
pub fn add_no_contraction(words: &mut Vec<u32>) -> Result<usize> {
    const MAGIC: u32 = 0x0723_0203;
    if words.len() < 5 || words[0] != MAGIC {
        return Err(Error::Gpu("not a SPIR-V module (bad magic number)".into()));
    }
    let (mut at, mut insert_at, mut results) = (5usize, None, Vec::new());
    while at < words.len() {
        let count = (words[at] >> 16) as usize;
        let opcode = words[at] & 0xffff;
        if count == 0 || at + count > words.len() {
            return Err(Error::Gpu(format!("ill-formed SPIR-V: instruction at word {at} has length {count}")));
        }
        if insert_at.is_none() && !BEFORE_TYPES.contains(&opcode) {
            insert_at = Some(at);
        }
        if FLOAT_ARITHMETIC.contains(&opcode) {
            if count < 3 {
                return Err(Error::Gpu(format!("ill-formed SPIR-V: opcode {opcode} at word {at} has no result")));
            }
            results.push(words[at + 2]);
        }
        at += count;
    }
    let insert_at = insert_at.unwrap_or(words.len());
    let decorations: Vec<u32> = results.iter().flat_map(|&id| [(3 << 16) | OP_DECORATE, id, NO_CONTRACTION]).collect();
    words.splice(insert_at..insert_at, decorations);
    Ok(results.len())
}

/// naga's SPIR-V of a WGSL compute shader, written with the options wgpu uses for a checked
/// module on Vulkan, for one entry point.
pub fn spirv_of(wgsl: &str, entry: &str) -> Result<Vec<u32>> {
    use naga::back::spv;
    use naga::proc::{BoundsCheckPolicies, BoundsCheckPolicy};
    let module =
        naga::front::wgsl::parse_str(wgsl).map_err(|e| Error::Gpu(format!("the kernel does not parse: {}", e.emit_to_string(wgsl))))?;
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .map_err(|e| Error::Gpu(format!("the kernel does not validate: {}", e.emit_to_string(wgsl))))?;
    let options = spv::Options {
        flags: spv::WriterFlags::empty(),
        // Bindings as declared (group → set, binding → binding): what wgpu's Vulkan backend does.
        fake_missing_bindings: true,
        bounds_check_policies: BoundsCheckPolicies {
            index: BoundsCheckPolicy::Restrict,
            buffer: BoundsCheckPolicy::Restrict,
            image_load: BoundsCheckPolicy::Restrict,
            binding_array: BoundsCheckPolicy::Unchecked,
        },
        force_loop_bounding: true,
        ..Default::default()
    };
    let pipeline = spv::PipelineOptions { shader_stage: naga::ShaderStage::Compute, entry_point: entry.to_string() };
    spv::write_vec(&module, &info, &options, Some(&pipeline)).map_err(|e| Error::Gpu(format!("SPIR-V writer: {e}")))
}

/// The reduced kernel (`shader::source`) as exact-float SPIR-V: naga's module plus
/// `NoContraction` on every float operation. Returns the words and the number of decorated
/// operations.
pub fn exact_kernel(precision: Precision, workgroup: u32) -> Result<(Vec<u32>, usize)> {
    let mut words = spirv_of(&super::shader::source(precision, workgroup), super::shader::ENTRY)?;
    let n = add_no_contraction(&mut words)?;
    Ok((words, n))
}

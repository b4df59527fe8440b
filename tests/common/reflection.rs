//! SPIR-V and naga reflection for the host/shader interface checks (tests/shader_interface.rs):
//! a module's words and instructions, its interface-only copy (function bodies and
//! `OpSpecConstantOp`s removed, which naga 31 cannot always read), parsing with naga, types
//! spelled out across modules, and the workgroup-size specialization constant.

use std::collections::BTreeSet;

use naga::{Expression, Handle, Literal, Module, Type, TypeInner};
use sppm::interface::SPEC_WORKGROUP_SIZE;

// ---------------------------------------------------------------------------------------------
// SPIR-V words.

pub const SPIRV_MAGIC: u32 = 0x0723_0203;
pub const OP_ENTRY_POINT: u32 = 15;
pub const OP_CONSTANT: u32 = 43;
pub const OP_SPEC_CONSTANT_COMPOSITE: u32 = 51;
pub const OP_SPEC_CONSTANT_OP: u32 = 52;
pub const OP_FUNCTION: u32 = 54;
pub const OP_FUNCTION_END: u32 = 56;
pub const OP_DECORATE: u32 = 71;
pub const OP_LABEL: u32 = 248;
pub const OP_RETURN: u32 = 253;
pub const DECORATION_SPEC_ID: u32 = 1;
pub const DECORATION_BUILT_IN: u32 = 11;
pub const BUILT_IN_WORKGROUP_SIZE: u32 = 25;

pub fn words(name: &str, spv: &[u8]) -> Vec<u32> {
    assert!(
        spv.len() % 4 == 0 && spv.len() >= 20,
        "{name}: SPIR-V is {} bytes",
        spv.len()
    );
    let words: Vec<u32> = spv
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(words[0], SPIRV_MAGIC, "{name}: not little-endian SPIR-V");
    words
}

/// The instructions after the 5-word header, each with its first word.
pub fn instructions(words: &[u32]) -> Vec<&[u32]> {
    let mut out = Vec::new();
    let mut rest = &words[5..];
    while let Some(&first) = rest.first() {
        let count = (first >> 16) as usize;
        assert!(
            count >= 1 && count <= rest.len(),
            "malformed SPIR-V instruction {first:#x}"
        );
        out.push(&rest[..count]);
        rest = &rest[count..];
    }
    out
}

pub fn opcode(inst: &[u32]) -> u32 {
    inst[0] & 0xffff
}

/// The module with every function removed except the entry points, whose bodies become
/// `OpLabel; OpReturn`, and without `OpSpecConstantOp` (only function bodies use them here).
/// Types, decorations, names, globals and specialization constants are kept word for word.
pub fn interface_only(words: &[u32]) -> Vec<u32> {
    let insts = instructions(words);
    let entry_functions: BTreeSet<u32> = insts
        .iter()
        .filter(|i| opcode(i) == OP_ENTRY_POINT)
        .map(|i| i[2])
        .collect();
    let mut out = words[..5].to_vec();
    let mut bound = words[3];
    let mut in_function: Option<bool> = None; // Some(kept)
    for inst in insts {
        match (in_function, opcode(inst)) {
            (None, OP_FUNCTION) => {
                let keep = entry_functions.contains(&inst[2]);
                if keep {
                    out.extend_from_slice(inst);
                    out.extend_from_slice(&[(2 << 16) | OP_LABEL, bound, (1 << 16) | OP_RETURN]);
                    bound += 1;
                }
                in_function = Some(keep);
            }
            (Some(keep), OP_FUNCTION_END) => {
                if keep {
                    out.extend_from_slice(inst);
                }
                in_function = None;
            }
            (Some(_), _) | (None, OP_SPEC_CONSTANT_OP) => {}
            (None, _) => out.extend_from_slice(inst),
        }
    }
    out[3] = bound;
    out
}

pub fn to_bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

/// Parses SPIR-V with naga, its texel buffers read as 1D storage images (`texel_buffers_as_1d`).
pub fn parse(bytes: &[u8]) -> Result<Module, naga::front::spv::Error> {
    let words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let bytes = to_bytes(&texel_buffers_as_1d(&words));
    naga::front::spv::parse_u8_slice(&bytes, &naga::front::spv::Options::default())
}

pub const OP_CAPABILITY: u32 = 17;
pub const OP_TYPE_IMAGE: u32 = 25;
pub const CAPABILITY_SHADER: u32 = 1;
pub const CAPABILITY_IMAGE_BUFFER: u32 = 47;
pub const DIM_1D: u32 = 0;
pub const DIM_BUFFER: u32 = 5;

/// naga 31 has no texel buffers (`imageBuffer`; "unsupported capability ImageBuffer"): their
/// image types become 1D storage images, which load the same way, and the capability becomes
/// a second `Shader`. Everything else is kept word for word.
pub fn texel_buffers_as_1d(words: &[u32]) -> Vec<u32> {
    let mut out = words[..5].to_vec();
    for inst in instructions(words) {
        let mut inst = inst.to_vec();
        match opcode(&inst) {
            OP_CAPABILITY if inst[1] == CAPABILITY_IMAGE_BUFFER => inst[1] = CAPABILITY_SHADER,
            OP_TYPE_IMAGE if inst[3] == DIM_BUFFER => inst[3] = DIM_1D,
            _ => {}
        }
        out.extend(inst);
    }
    out
}

/// The naga module reflecting `name`'s interface (see `interface_only`).
pub fn interface_module(name: &str, spv: &[u8]) -> Module {
    parse(&to_bytes(&interface_only(&words(name, spv))))
        .unwrap_or_else(|e| panic!("{name}: naga cannot parse the interface-only module: {e}"))
}

/// An error and its `source()` chain on one line.
pub fn error_chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        source = cause.source();
    }
    text
}

pub fn type_name(module: &Module, ty: Handle<Type>) -> String {
    module.types[ty]
        .name
        .clone()
        .unwrap_or_else(|| format!("{:?}", module.types[ty].inner))
}

/// A type with the types it refers to spelled out (handles differ between modules).
pub fn deep_type(module: &Module, ty: Handle<Type>) -> String {
    let t = &module.types[ty];
    match &t.inner {
        TypeInner::Struct { members, span } => {
            let members: Vec<String> = members
                .iter()
                .map(|m| format!("{:?}@{}: {}", m.name, m.offset, deep_type(module, m.ty)))
                .collect();
            format!("{:?} struct({span}) {{ {} }}", t.name, members.join(", "))
        }
        TypeInner::Array { base, size, stride } => {
            format!("[{}; {size:?}] stride {stride}", deep_type(module, *base))
        }
        // naga turns the types of atomically accessed values into `Atomic` when it parses the
        // function bodies; the interface-only module has none.
        TypeInner::Atomic(scalar) => format!("{:?}", TypeInner::Scalar(*scalar)),
        other => format!("{other:?}"),
    }
}

/// The one override with `SpecId == SPEC_WORKGROUP_SIZE`, if there is exactly one.
pub fn workgroup_size_override(module: &Module) -> Option<Handle<naga::Override>> {
    let mut found = module
        .overrides
        .iter()
        .filter(|(_, o)| o.id.map(u32::from) == Some(SPEC_WORKGROUP_SIZE))
        .map(|(h, _)| h);
    let first = found.next();
    if found.next().is_some() {
        None
    } else {
        first
    }
}

/// naga's image of glslang's `gl_WorkGroupSize = OpSpecConstantComposite (x, 1, 1)`: an unnamed
/// constant `vec3<u32>(override, 1, 1)`. Returns (constant, its init) when `x` is `over`.
pub fn workgroup_size_constant(
    module: &Module,
    over: Handle<naga::Override>,
) -> Option<(Handle<naga::Constant>, Handle<Expression>)> {
    module.constants.iter().find_map(|(h, c)| match &module.global_expressions[c.init] {
        Expression::Compose { components, .. } if matches!(module.global_expressions[components[0]], Expression::Override(o) if o == over) => Some((h, c.init)),
        _ => None,
    })
}

/// naga 31 turns `OpSpecConstantComposite` into a `Constant` whose initializer reads an
/// `Override`, which its own validator rejects ("Initializer must be a const-expression"). For
/// validation only, replace that component with the override's default value (what naga already
/// does for the entry point's `workgroup_size`).
pub fn patch_workgroup_size_for_validation(module: &mut Module) {
    let Some(over) = workgroup_size_override(module) else {
        return;
    };
    let Some(default) = module.overrides[over].init else {
        return;
    };
    let Some((_, init)) = workgroup_size_constant(module, over) else {
        return;
    };
    if let Expression::Compose { components, .. } = &mut module.global_expressions[init] {
        components[0] = default;
    }
}

/// The value of a `u32` global expression: a literal or a constant holding one.
pub fn global_u32(module: &Module, expr: Handle<Expression>) -> Option<u32> {
    match module.global_expressions[expr] {
        Expression::Literal(Literal::U32(v)) => Some(v),
        Expression::Constant(c) => global_u32(module, module.constants[c].init),
        _ => None,
    }
}

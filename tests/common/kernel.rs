//! One dispatch of a test-only kernel (shaders/tests/*.comp) on the renderer's descriptor
//! layout: buffers uploaded to the bindings it reads, read back after.

use sppm::gpu::{ComputePipeline, DescriptorBindings, GpuBuffer, GpuContext};
use sppm::interface::{PushConstants, BINDING_BVH_TEXELS, BVH_TEXELS_WIDTH, SPEC_WORKGROUP_SIZE};
use sppm::render::{bind_buffer_and_views, create_buffer_for};

/// Workgroup size of the test kernels.
pub const WORKGROUP: u32 = 64;

/// A buffer of a test kernel: its binding, debug name and contents.
pub struct KernelBuffer<'b> {
    pub binding: u32,
    pub name: &'static str,
    pub bytes: &'b [u8],
}

/// A storage buffer of at least `size` bytes bound at `binding`, and at the texel views the
/// renderer reads it through (`sppm::render::TEXEL_VIEWS`: lights, materials, photons, grid).
pub fn bound_buffer(
    ctx: &GpuContext,
    bindings: &DescriptorBindings,
    binding: u32,
    name: &str,
    size: u64,
) -> GpuBuffer {
    let size = size.max(4).next_multiple_of(16);
    let buffer = create_buffer_for(ctx, binding, name, size)
        .unwrap_or_else(|e| panic!("test buffer {name}: {e}"));
    bind_buffer_and_views(ctx, bindings, binding, &buffer);
    buffer
}

/// Runs kernel `name` (`spirv`, specialized by `spec` besides its workgroup size) once with
/// `push` over `invocations` invocations, `buffers` bound; the buffers' bytes after, in order.
pub fn run_kernel(
    ctx: &GpuContext,
    shader: (&'static str, &[u8]),
    spec: &[(u32, u32)],
    buffers: &[KernelBuffer],
    push: &PushConstants,
    invocations: u32,
) -> Vec<Vec<u8>> {
    run_kernel_with_bvh(ctx, shader, spec, buffers, &[], push, invocations)
}

/// [`run_kernel`] with the BVH image (`BINDING_BVH_TEXELS`) holding `bvh_texels`, whole rows of
/// `BVH_TEXELS_WIDTH` as `sppm::interface::bvh_image_texels` gives them (one row of zeros when
/// empty: a kernel that includes lib/trace.glsl may read the binding).
pub fn run_kernel_with_bvh(
    ctx: &GpuContext,
    (name, spirv): (&'static str, &[u8]),
    spec: &[(u32, u32)],
    buffers: &[KernelBuffer],
    bvh_texels: &[[f32; 4]],
    push: &PushConstants,
    invocations: u32,
) -> Vec<Vec<u8>> {
    let bindings = super::kernel_bindings(ctx);
    let zero_row = vec![[0.0f32; 4]; BVH_TEXELS_WIDTH as usize];
    let bvh_texels = if bvh_texels.is_empty() {
        &zero_row
    } else {
        bvh_texels
    };
    let rows = bvh_texels.len().div_ceil(BVH_TEXELS_WIDTH as usize) as u32;
    let bvh_image = ctx
        .create_texel_image("test bvh image", BVH_TEXELS_WIDTH, rows)
        .expect("test bvh image");
    ctx.upload_image(&bvh_image, bvh_texels)
        .expect("test bvh image upload");
    bindings.bind_storage_image(ctx, BINDING_BVH_TEXELS, &bvh_image);
    let made: Vec<GpuBuffer> = buffers
        .iter()
        .map(|b| {
            let buffer = bound_buffer(ctx, &bindings, b.binding, b.name, b.bytes.len() as u64);
            ctx.upload(&buffer, 0, b.bytes).expect("upload");
            buffer
        })
        .collect();
    let spec: Vec<(u32, u32)> = [(SPEC_WORKGROUP_SIZE, WORKGROUP)]
        .into_iter()
        .chain(spec.iter().copied())
        .collect();
    let pipeline = ComputePipeline::new(ctx, &bindings, name, spirv, WORKGROUP, &spec)
        .expect("test kernel pipeline");
    ctx.submit_and_wait(name, |rec| {
        rec.barrier();
        rec.dispatch(
            &pipeline,
            &bindings,
            bytemuck::bytes_of(push),
            pipeline.groups_for(invocations),
            None,
        );
    })
    .expect("test kernel dispatch");
    let after = buffers
        .iter()
        .zip(&made)
        .map(|(b, buffer)| {
            let bytes = ctx.download(buffer).expect("test kernel readback");
            bytes[..b.bytes.len()].to_vec()
        })
        .collect();
    pipeline.destroy(ctx);
    bindings.destroy(ctx);
    for buffer in made {
        ctx.destroy_buffer(buffer);
    }
    ctx.destroy_image(bvh_image);
    after
}

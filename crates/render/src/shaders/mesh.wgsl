// Draws the meshes displaced to one class's virtual vertices, read from the buffer the compute
// pass (or the CPU) filled. Prepended to `mesh_common.wgsl`.

fn vertex_of(i: u32, slot: u32) -> vec4<f32> {
    return vv[slot * cam.vertices + i];
}

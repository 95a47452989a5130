// Draws the meshes displaced to one class's virtual vertices, as the compute pass (or the CPU)
// solved them: attribute 0. Prepended to `mesh_common.wgsl`.

fn vertex_at(i: u32, slot: u32, v: vec4<f32>) -> vec4<f32> {
    return v;
}

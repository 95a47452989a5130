// The vertex mode: the vertex shader solves the virtual vertex itself (the parallel-stack classes;
// no compute pass). Slots whose class is not a stack (`slot_class` is 0xffffffff) read the virtual
// vertices solved elsewhere (attribute 0), as `mesh.wgsl` does. Prepended to `mesh_common.wgsl` and
// `stack_lib.wgsl`.

// The stack solver's iteration budget (`RenderOptions::max_iterations`).
override STACK_ITERATIONS: u32 = 64u;

@group(0) @binding(4) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> class_data: array<f32>;
@group(0) @binding(6) var<storage, read> slot_class: array<u32>;

fn vertex_at(i: u32, slot: u32, v: vec4<f32>) -> vec4<f32> {
    let c = slot_class[slot];
    if c == 0xffffffffu {
        return v;
    }
    return stack_solve(c, points[i].xyz, STACK_ITERATIONS);
}

// Virtual vertices of the planar path classes whose unfolded planes are parallel: the slab
// equation generalised to a stack of layers (vitreous-core's `stack::solve_stack`, in f32).
//
// Coordinates are relative to the eye. Per class (48 floats, see `gpu::solve::StackClass`):
//   [0..9)   the mirror map's matrix, column-major (unfolding the class's reflections)
//   [9..12)  its offset: M' = A M + b
//   [12..15) the unit normal u of the stack, oriented from the eye into the planes
//   [15]     k, the number of refracting planes (1..=16)
//   [16..32) s_j = u . (plane_j - eye), increasing
//   [32..48) n_j for the k + 1 layers (only 16 fit: k <= 15 for a full stack)
// Per output (vertex, class): V.xyz and a status in w: 0 solved, 3 wrong side, 5 unreachable,
// 7 not converged (the codes of vitreous-core's NoPath).

struct Params {
    vertices: u32,
    classes: u32,
    max_iterations: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> class_data: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;
// The output slot of each class: it writes out[slot * vertices + v].
@group(0) @binding(4) var<storage, read> class_slot: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let v = gid.x;
    let c = gid.y;
    if v >= params.vertices || c >= params.classes {
        return;
    }
    out[class_slot[c] * params.vertices + v] = stack_solve(c, points[v].xyz, params.max_iterations);
}

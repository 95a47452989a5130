//! Uniform tessellation: straight edges seen through glass must bend, and a displaced triangle
//! keeps its edges straight, so triangles are split until no edge is longer than a bound.
use glam::DVec3;

/// Splits every triangle (midpoint subdivision, 4 children) until its longest edge is at most
/// `max_edge`, or `max_triangles` would be exceeded. Returns positions, uvs and triangles.
pub fn tessellate(
    positions: &[DVec3],
    uvs: &[[f64; 2]],
    tris: &[[u32; 3]],
    max_edge: f64,
    max_triangles: usize,
) -> (Vec<DVec3>, Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let mut pos = positions.to_vec();
    let mut uv = uvs.to_vec();
    let mut out = Vec::new();
    let mut stack: Vec<[u32; 3]> = tris.to_vec();
    while let Some(t) = stack.pop() {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        let longest = (b - a).length().max((c - b).length()).max((a - c).length());
        if longest <= max_edge || out.len() + stack.len() * 4 >= max_triangles {
            out.push(t);
            continue;
        }
        let mut mid = |i: u32, j: u32| -> u32 {
            pos.push(0.5 * (pos[i as usize] + pos[j as usize]));
            let (p, q) = (uv[i as usize], uv[j as usize]);
            uv.push([0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]);
            (pos.len() - 1) as u32
        };
        let (ab, bc, ca) = (mid(t[0], t[1]), mid(t[1], t[2]), mid(t[2], t[0]));
        stack.extend([[t[0], ab, ca], [ab, t[1], bc], [ca, bc, t[2]], [ab, bc, ca]]);
    }
    (pos, uv, out)
}

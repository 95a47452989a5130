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

/// Where a vertex's solve for a class starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hint {
    /// Nowhere: the solver searches.
    Cold,
    /// The virtual vertex of a vertex earlier in the mesh's order, maybe far away: a start, and
    /// where it leads nowhere the solver searches.
    Earlier(DVec3),
    /// The virtual vertex of an end of the edge this point lies on (its midpoint, where a class's
    /// image ends along it, or a point the search for that end tries): the image on that end's
    /// sheet of the class's image (where the class does not show at that end, maybe the chord
    /// point that stands in for it, [`Adaptive::virtual_vertices`]), or none where the sheet
    /// ends along the edge.
    EdgeEnd(DVec3),
}

/// Adaptive tessellation: an edge is split when, seen through any class, the displaced image of
/// its midpoint lies more than `tolerance` pixels from where the rasteriser puts it: the
/// projection of the midpoint of its displaced ends (perspective-correct interpolation puts the
/// texture's midpoint there), which bounds both the straightness of the displaced edge and the
/// swimming of its texture; unless its image jumps (the midpoint's image within `JUMP` of the
/// image's length of one end's, the image longer than `JUMP_LENGTH` tolerances: two sheets of
/// a folded image), where halving it never ends and it is left whole. Where a class's image ends
/// along an edge (one end without a path), the edge is split while its image's half next to the
/// path (where the midpoint has one) or the edge itself seen directly (where it has none) is
/// longer than `tolerance`: not at its midpoint, but where the image ends, found by bisecting
/// the edge to `END_PRECISION` of the tolerance seen directly; the new vertex is marked as the
/// class's end, and its edges to vertices without that class's path stay whole for it. An end
/// found at the edge's end with a path leaves the edge whole for that class. Edges are judged on
/// their own (both triangles of an edge get its one new vertex) and triangles split by how many
/// of their edges are split (1: two triangles, 2: three, 3: four), so neighbours agree and no
/// crack opens. `virtual_pos(class, p, near)` is the virtual vertex (`None`: no path), cached
/// per vertex; `near` is a neighbouring vertex's for the same class, where it has one (a split
/// vertex's: an end's, [`Hint::EdgeEnd`]), a start for solvers that search; `project` maps it to
/// pixels; `visible(class, pixel)` says whether the class shows anywhere near the pixel (an edge
/// whose ends' images are not is left alone). Stops after `max_levels` rounds or at
/// `max_triangles`.
#[allow(clippy::too_many_arguments)]
pub fn adaptive(
    positions: &[DVec3],
    uvs: &[[f64; 2]],
    tris: &[[u32; 3]],
    classes: usize,
    virtual_pos: &(dyn Fn(usize, DVec3, Hint) -> Option<DVec3> + Sync),
    project: &(dyn Fn(DVec3) -> Option<[f64; 2]> + Sync),
    visible: &(dyn Fn(usize, [f64; 2]) -> bool + Sync),
    tolerance: f64,
    max_triangles: usize,
    max_levels: usize,
) -> Adaptive {
    // Every solve counted (the view reports them).
    let solves = std::sync::atomic::AtomicUsize::new(0);
    let virtual_pos = |c: usize, p: DVec3, near: Hint| {
        solves.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        virtual_pos(c, p, near)
    };
    let mut pos = positions.to_vec();
    let mut uv = uvs.to_vec();
    let mut tris = tris.to_vec();
    // The given vertices in chunks of neighbours (in the mesh's order), each class's solve started
    // from the last answer of the chunk.
    let mut vp: Vec<Vec<Option<DVec3>>> = crate::par::flat_map_chunks(&pos, 64, |_, chunk| {
        let mut last: Vec<Option<DVec3>> = vec![None; classes];
        chunk
            .iter()
            .map(|p| {
                let v: Vec<Option<DVec3>> = (0..classes)
                    .map(|c| virtual_pos(c, *p, last[c].map_or(Hint::Cold, Hint::Earlier)))
                    .collect();
                for (l, x) in last.iter_mut().zip(&v) {
                    *l = x.or(*l);
                }
                v
            })
            .collect::<Vec<_>>()
    });
    // Per vertex, the classes whose virtual vertex there shows (`visible` at its projection),
    // a bit per class: the edges' test reads them, never projecting an end again.
    let seen = |c: usize, v: DVec3| project(v).is_some_and(|q| visible(c, q));
    let words = classes.div_ceil(64);
    let shows_of = |v: &[Option<DVec3>]| {
        let mut bits = vec![0u64; words];
        for (c, v) in v.iter().enumerate() {
            if v.is_some_and(|v| seen(c, v)) {
                set_bit(&mut bits, c);
            }
        }
        bits
    };
    let mut shows = Shows {
        words,
        bits: crate::par::map(&vp, |v| shows_of(v)).concat(),
    };
    // Per vertex, the classes whose image ends there (a bit per class): the vertex was put where
    // the search along a split edge found the class's image to end.
    let mut ends = Shows {
        words,
        bits: vec![0; shows.bits.len()],
    };
    let dist = |a: Option<[f64; 2]>, b: Option<[f64; 2]>| match (a, b) {
        (Some(a), Some(b)) => ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt(),
        _ => 0.0,
    };
    // The image of an edge jumps where its midpoint's image lies next to one end's and far from
    // the other's (within JUMP of the image's length, itself longer than JUMP_LENGTH tolerances):
    // its ends lie on two sheets of a folded image (a ball's internal reflections, each side of
    // its rainbow) or the solves found two roots. Halving such an edge leaves one half that still
    // jumps, round after round (on paperweight, nine tenths of the splits of the last rounds,
    // each judged whole by the FLIP it changed: none); it is left whole.
    let jumps = |a: Option<[f64; 2]>, m: Option<[f64; 2]>, b: Option<[f64; 2]>| {
        if a.is_none() || m.is_none() || b.is_none() {
            return false;
        }
        let (l1, l2) = (dist(a, m), dist(m, b));
        let r = l1 / (l1 + l2);
        l1 + l2 > JUMP_LENGTH * tolerance && !(JUMP..=1.0 - JUMP).contains(&r)
    };
    // An edge judged whole stays whole: its ends and their virtual vertices do not change, so it
    // is not judged (its midpoint not solved) again in later rounds.
    let mut settled: EdgeSet = EdgeSet::default();
    // The triangles made in the last round (at first, all). A triangle made earlier and not split
    // since has every edge settled (judged whole; an edge it shares with a newer triangle too), so
    // no later round splits it: only the fresh triangles' edges are judged.
    let mut fresh: Vec<bool> = vec![true; tris.len()];
    for _ in 0..max_levels {
        let mut edges: Vec<(u32, u32)> = tris
            .iter()
            .zip(&fresh)
            .filter(|(_, f)| **f)
            .flat_map(|(t, _)| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .filter(|e| !settled.contains(e))
            .collect();
        edges.sort_unstable();
        edges.dedup();
        // Per edge: whether to split it, where, and the new vertex's virtual vertices when it is
        // split (the midpoint's solved once: the test needs them, and so does a new vertex at
        // the midpoint).
        let judged: Vec<Option<Split>> = crate::par::map(&edges, |&(a, b)| {
            let (pa, pb) = (pos[a as usize], pos[b as usize]);
            let m = 0.5 * (pa + pb);
            // The midpoint's solves made by the test, by class: of the classes shown at an end,
            // those up to the first that splits the edge.
            let mut vm: Vec<(usize, Option<DVec3>)> = Vec::new();
            let near = |c: usize| vp[a as usize][c].or(vp[b as usize][c]);
            let hint = |c: usize| near(c).map_or(Hint::Cold, Hint::EdgeEnd);
            let made = |vm: &[(usize, Option<DVec3>)], c: usize| vm.iter().find(|e| e.0 == c).map(|e| e.1);
            let mut at = |c: usize| match made(&vm, c) {
                Some(v) => v,
                None => {
                    let v = virtual_pos(c, m, hint(c));
                    vm.push((c, v));
                    v
                }
            };
            let (sa, sb) = (shows.of(a as usize), shows.of(b as usize));
            let direct = dist(project(pa), project(pb));
            // Where the class that splits the edge because its image ends along it ends.
            let mut bracket: Option<Bracket> = None;
            // Split where the image ends, when a class's does: bisected along the edge (solves
            // alone, no triangles) until the bracket is END_PRECISION of the tolerance long seen
            // directly, and the new vertex marked as the image's end. Midpoint splits bring the
            // end only twice as close a round while the edges along it double, and where the
            // image is stretched without bound at its end (a fold, the rainbow of a ball's
            // internal reflection, where the image's distance to its end grows as the square
            // root of the object's) a round brings it only sqrt(2) times closer. `None` where
            // the edge's length on screen is unknown (an end behind the eye).
            let find_end = |mut br: Bracket| {
                let precise = END_PRECISION * tolerance;
                if !(direct > 0.0) {
                    return None;
                }
                for _ in 0..MAX_BISECTIONS {
                    if (br.bad - br.good).abs() * direct <= precise {
                        break;
                    }
                    let t = 0.5 * (br.good + br.bad);
                    match virtual_pos(br.class, pa.lerp(pb, t), Hint::EdgeEnd(br.v)) {
                        Some(v) => (br.good, br.v) = (t, v),
                        None => br.bad = t,
                    }
                }
                ((br.bad - br.good).abs() * direct <= precise).then_some(br)
            };
            // Only a class that shows at an end can split the edge (one that shows at neither,
            // or has no path at either, leaves it whole).
            let split = union_bits(sa, sb).any(|c| match (vp[a as usize][c], vp[b as usize][c]) {
                // The image bends by more than the tolerance: split, unless it jumps.
                (Some(va), Some(vb)) => match at(c) {
                    Some(v) => {
                        let (qa, qm, qb) = (project(va), project(v), project(vb));
                        dist(qm, project(0.5 * (va + vb))) > tolerance && !jumps(qa, qm, qb)
                    }
                    None => true,
                },
                (None, None) => false,
                // The class's image ends along the edge: split while the edge is longer than
                // the tolerance on screen (its image's half, or the edge itself seen directly),
                // unless the end with a path is where the image ends (found by an earlier split),
                // where the search finds it there.
                (Some(v), None) | (None, Some(v)) => {
                    let (end, t_end, t_none) = if vp[a as usize][c].is_some() {
                        (a, 0.0, 1.0)
                    } else {
                        (b, 1.0, 0.0)
                    };
                    if has_bit(ends.of(end as usize), c) {
                        return false;
                    }
                    let (splits, good, v_good, bad) = match at(c) {
                        Some(v2) => (dist(project(v2), project(v)) > tolerance, 0.5, v2, t_none),
                        None => (direct > tolerance, t_end, v, 0.5),
                    };
                    if !splits {
                        return false;
                    }
                    match find_end(Bracket {
                        class: c,
                        good,
                        v: v_good,
                        bad,
                    }) {
                        // At the end with a path: the edge is whole for this class.
                        Some(br) if br.good == t_end => false,
                        Some(br) => {
                            bracket = Some(br);
                            true
                        }
                        None => true,
                    }
                }
            });
            if !split {
                return None;
            }
            let t = bracket.map_or(0.5, |br| br.good);
            let p = pa.lerp(pb, t);
            // The new vertex's virtual vertices, solved from an end's answer for the classes
            // with a path at an end (the test's at a midpoint). A class with a path at neither
            // end is not solved at the new vertex (`None`), as the test above does not judge
            // the edge by it: an image narrower than the edge that crosses it between its ends
            // is lost there (it was lost with the edge's own triangles before; a triangle of
            // three such vertices now loses it too). A class whose image shows at neither end
            // (the edge is split for another class) is not solved either: the new vertex takes
            // the point of the ends' virtual vertices' chord, a point of the unsplit edge's own
            // image, so that the class draws there what it drew before the split; unless that
            // point shows the class, where it is solved. Each class is so refined only where
            // it shows.
            let v: Vec<Option<DVec3>> = (0..classes)
                .map(|c| {
                    if let Some(br) = bracket.filter(|br| br.class == c) {
                        return Some(br.v);
                    }
                    match (vp[a as usize][c], vp[b as usize][c]) {
                        // (The test above solved no midpoint for such a class.)
                        (Some(va), Some(vb)) if !has_bit(sa, c) && !has_bit(sb, c) => {
                            let chord = va.lerp(vb, t);
                            if seen(c, chord) {
                                virtual_pos(c, p, Hint::EdgeEnd(if t <= 0.5 { va } else { vb }))
                            } else {
                                Some(chord)
                            }
                        }
                        (va, vb) => {
                            let near = if t <= 0.5 { va.or(vb) } else { vb.or(va) };
                            match near {
                                Some(v) => match made(&vm, c).filter(|_| t == 0.5) {
                                    Some(v) => v,
                                    None => virtual_pos(c, p, Hint::EdgeEnd(v)),
                                },
                                None => None,
                            }
                        }
                    }
                })
                .collect();
            let shows = shows_of(&v);
            let mut ends = vec![0u64; words];
            if let Some(br) = bracket {
                set_bit(&mut ends, br.class);
            }
            Some(Split {
                t,
                virtuals: v,
                shows,
                ends,
            })
        });
        if judged.iter().all(Option::is_none) {
            break;
        }
        let mut mid: EdgeMap<u32> = EdgeMap::default();
        for (&(a, b), judged) in edges.iter().zip(judged) {
            if judged.is_none() {
                settled.insert((a, b));
            }
            if let Some(Split {
                t,
                virtuals,
                shows: bits,
                ends: end_bits,
            }) = judged
            {
                vp.push(virtuals);
                shows.bits.extend(bits);
                ends.bits.extend(end_bits);
                pos.push(pos[a as usize].lerp(pos[b as usize], t));
                let (p, q) = (uv[a as usize], uv[b as usize]);
                uv.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
                mid.insert((a, b), (pos.len() - 1) as u32);
            }
        }
        let m_of = |a: u32, b: u32| mid.get(&(a.min(b), a.max(b))).copied();
        let mut next = Vec::with_capacity(tris.len() * 2);
        let mut next_fresh = Vec::with_capacity(tris.len() * 2);
        for (t, &f) in tris.iter().zip(&fresh) {
            let [a, b, c] = *t;
            let split = if f {
                (m_of(a, b), m_of(b, c), m_of(c, a))
            } else {
                (None, None, None)
            };
            let made = next.len();
            match split {
                (None, None, None) => next.push(*t),
                (Some(ab), None, None) => next.extend([[a, ab, c], [ab, b, c]]),
                (None, Some(bc), None) => next.extend([[a, b, bc], [a, bc, c]]),
                (None, None, Some(ca)) => next.extend([[a, b, ca], [ca, b, c]]),
                (Some(ab), Some(bc), None) => next.extend([[a, ab, c], [ab, bc, c], [ab, b, bc]]),
                (None, Some(bc), Some(ca)) => next.extend([[a, b, ca], [ca, b, bc], [ca, bc, c]]),
                (Some(ab), None, Some(ca)) => next.extend([[a, ab, ca], [ab, b, c], [ab, c, ca]]),
                (Some(ab), Some(bc), Some(ca)) => {
                    next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]])
                }
            }
            // A triangle kept whole is fresh no more; the pieces of a split one are.
            let pieces = next.len() - made;
            next_fresh.extend(std::iter::repeat_n(pieces > 1, pieces));
        }
        tris = next;
        fresh = next_fresh;
        if tris.len() >= max_triangles {
            break;
        }
    }
    Adaptive {
        positions: pos,
        uvs: uv,
        tris,
        virtual_vertices: vp,
        solves: solves.into_inner(),
    }
}

/// An edge's image jumps where its midpoint's lies within this fraction of the image's length of
/// one end's. A smooth image that far from even grows as `t^4.3` or faster from one end.
const JUMP: f64 = 0.05;

/// ... and the image is longer than this many tolerances.
const JUMP_LENGTH: f64 = 8.0;

/// A split edge's new vertex, at `t` along the edge from its lower-numbered end: each class's
/// virtual vertex there, the bits of the classes that show there and of those whose image ends
/// there ([`Shows`]).
struct Split {
    t: f64,
    virtuals: Vec<Option<DVec3>>,
    shows: Vec<u64>,
    ends: Vec<u64>,
}

/// Where a class's image ends along an edge, bracketed by two points of the edge's parameter:
/// `good` with a path (its virtual vertex `v`), `bad` without.
#[derive(Clone, Copy)]
struct Bracket {
    class: usize,
    good: f64,
    v: DVec3,
    bad: f64,
}

/// The bracket of a class's image's end along an edge is bisected until it is this fraction of
/// the tolerance long seen directly (the midpoint splits that did this before stopped at the
/// whole tolerance). Finer costs more than it gains: at 1/256 the vertices next to a fold's end
/// sit where its image is steepest, and the curvature test splits their edges round after round
/// (paperweight, 512 x 512: 231,000 solves a view against 161,000 at 1/2, the same FLIP).
const END_PRECISION: f64 = 0.5;

/// At most this many bisections of a bracket (from an edge the screen's size long).
const MAX_BISECTIONS: usize = 24;

/// A bit per class per vertex, `words` `u64`s a vertex.
struct Shows {
    words: usize,
    bits: Vec<u64>,
}

impl Shows {
    fn of(&self, vertex: usize) -> &[u64] {
        &self.bits[vertex * self.words..(vertex + 1) * self.words]
    }
}

fn has_bit(bits: &[u64], c: usize) -> bool {
    bits[c / 64] >> (c % 64) & 1 == 1
}

fn set_bit(bits: &mut [u64], c: usize) {
    bits[c / 64] |= 1 << (c % 64);
}

/// The classes (bit numbers) set in either of two bit sets, in increasing order.
fn union_bits<'a>(a: &'a [u64], b: &'a [u64]) -> impl Iterator<Item = usize> + 'a {
    a.iter().zip(b).enumerate().flat_map(|(w, (x, y))| {
        let mut bits = x | y;
        std::iter::from_fn(move || {
            (bits != 0).then(|| {
                let t = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                w * 64 + t
            })
        })
    })
}

/// A hash of an edge's two vertex numbers (FxHash's multiply and rotate: the edges are small
/// integers from the mesh, not input an adversary picks, and SipHash was a tenth of the pass).
#[derive(Default)]
struct EdgeHash(u64);

impl std::hash::Hasher for EdgeHash {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u32(b as u32);
        }
    }

    fn write_u32(&mut self, i: u32) {
        self.0 = (self.0.rotate_left(5) ^ i as u64).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

type EdgeSet = std::collections::HashSet<(u32, u32), std::hash::BuildHasherDefault<EdgeHash>>;
type EdgeMap<V> = std::collections::HashMap<(u32, u32), V, std::hash::BuildHasherDefault<EdgeHash>>;

/// What [`adaptive`] makes.
pub struct Adaptive {
    /// Positions.
    pub positions: Vec<DVec3>,
    /// Texture coordinates.
    pub uvs: Vec<[f64; 2]>,
    /// Triangles.
    pub tris: Vec<[u32; 3]>,
    /// Per vertex, each class's virtual vertex: as `virtual_pos` gave it, or, where the class
    /// shows at neither end of the edge the vertex splits, the point of the ends' chord at the
    /// vertex's place along the edge.
    pub virtual_vertices: Vec<Vec<Option<DVec3>>>,
    /// The calls of `virtual_pos`.
    pub solves: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square of side 4 in z = 5, seen from the origin, as two triangles (below and above its
    /// diagonal y = x).
    fn square() -> ([DVec3; 4], [[u32; 3]; 2]) {
        let pos = [
            DVec3::new(-2.0, -2.0, 5.0),
            DVec3::new(2.0, -2.0, 5.0),
            DVec3::new(2.0, 2.0, 5.0),
            DVec3::new(-2.0, 2.0, 5.0),
        ];
        (pos, [[0, 1, 2], [0, 2, 3]])
    }

    fn area(pos: &[DVec3], t: &[[u32; 3]]) -> f64 {
        t.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pos[i as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// [`adaptive`] with one class shown everywhere, seen by a camera at the origin (100 px a
    /// unit at unit depth), the uvs all zero, at most 1 << 20 triangles and 10 rounds.
    fn adapt(
        pos: &[DVec3],
        tris: &[[u32; 3]],
        class: &(dyn Fn(usize, DVec3, Hint) -> Option<DVec3> + Sync),
        tolerance: f64,
    ) -> Adaptive {
        let project = |v: DVec3| Some([100.0 * v.x / v.z, 100.0 * v.y / v.z]);
        adaptive(
            pos,
            &vec![[0.0, 0.0]; pos.len()],
            tris,
            1,
            class,
            &project,
            &|_, _| true,
            tolerance,
            1 << 20,
            10,
        )
    }

    /// Conforming: every edge is shared by at most two triangles, and no vertex lies inside
    /// another triangle's edge (a T-junction, where a crack would open): an edge of one
    /// triangle lies on the boundary of the square of [`square`].
    fn assert_conforming(p: &[DVec3], t: &[[u32; 3]]) {
        let mut count = std::collections::HashMap::new();
        for tri in t {
            for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
                *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        assert!(count.values().all(|&n| n <= 2));
        for (&(a, b), _) in count.iter().filter(|(_, n)| **n == 1) {
            let (pa, pb) = (p[a as usize], p[b as usize]);
            let on_boundary = |q: DVec3| (q.x.abs() - 2.0).abs() < 1e-12 || (q.y.abs() - 2.0).abs() < 1e-12;
            assert!(
                on_boundary(0.5 * (pa + pb)),
                "inner edge {pa:?}-{pb:?} has one triangle"
            );
        }
    }

    #[test]
    fn an_image_that_ends_along_edges_is_split_at_its_end() {
        // The square in z = 5 (20 px a unit) seen through a class that shows it as it is for
        // x < X0 and has no path beyond (a glass's face ending there). Midpoint splits halve
        // every edge that crosses the end, round after round, until it is the tolerance long
        // on screen; the search along an edge puts one vertex at the end, and the edges from it
        // across are left whole.
        const X0: f64 = 0.3;
        let (pos, tris) = square();
        let ends = |_c: usize, p: DVec3, _near: Hint| (p.x < X0).then_some(p);
        let tolerance = 0.25;
        let a = adapt(&pos, &tris, &ends, tolerance);
        assert_conforming(&a.positions, &a.tris);
        assert!((area(&a.positions, &a.tris) - 16.0).abs() < 1e-9);
        let mut at_end = 0;
        for (q, v) in a.positions.iter().zip(&a.virtual_vertices) {
            assert_eq!(v[0], ends(0, *q, Hint::Cold));
            if v[0].is_some() && 20.0 * (X0 - q.x) <= END_PRECISION * tolerance {
                at_end += 1;
            }
        }
        // The square's edges y = -2 and y = 2 and its diagonal cross the end, and the edges
        // split from them.
        assert!(at_end >= 3, "{at_end} vertices at the image's end");
        // Midpoint splits make 532 triangles here with 507 solves, the search 6 with 41.
        assert!(
            a.tris.len() < 50 && a.solves < 100,
            "{} triangles, {} solves",
            a.tris.len(),
            a.solves
        );
    }

    #[test]
    fn a_narrow_image_and_a_curved_end_are_covered() {
        // Classes that show the square as it is inside a strip 0.16 wide (3.2 px at 20 px a
        // unit), and inside a disc of radius 1.3, the square first cut to edges of at most 0.3
        // (as the renderer's uniform start does): the triangles whose three vertices have a path
        // cover the region but for a band the tolerance wide along its boundary.
        let (pos, tris) = square();
        let (pos, _, tris) = tessellate(&pos, &[[0.0, 0.0]; 4], &tris, 0.3, 1 << 20);
        let tolerance = 0.25;
        let strip = |_c: usize, p: DVec3, _near: Hint| ((p.x - 0.3).abs() < 0.08).then_some(p);
        let disc = |_c: usize, p: DVec3, _near: Hint| (p.x * p.x + p.y * p.y < 1.69).then_some(p);
        // A class's virtual vertex, the region's area and the length of its boundary.
        type Region<'a> = (&'a (dyn Fn(usize, DVec3, Hint) -> Option<DVec3> + Sync), f64, f64);
        let regions: [Region; 2] = [
            (&strip, 0.16 * 4.0, 2.0 * 4.0),
            (
                &disc,
                std::f64::consts::PI * 1.69,
                2.0 * std::f64::consts::PI * 1.3,
            ),
        ];
        for (class, area_in, boundary) in regions {
            let a = adapt(&pos, &tris, &class, tolerance);
            let drawn: Vec<[u32; 3]> = a
                .tris
                .iter()
                .copied()
                .filter(|t| t.iter().all(|&i| a.virtual_vertices[i as usize][0].is_some()))
                .collect();
            let covered = area(&a.positions, &drawn);
            // A band of the tolerance (in units: 20 px a unit) along the boundary.
            let band = boundary * tolerance / 20.0;
            assert!(
                covered > area_in - band && covered <= area_in + 1e-9,
                "covered {covered} of {area_in} (band {band}), {} triangles",
                a.tris.len()
            );
        }
    }

    #[test]
    fn an_image_that_jumps_is_not_split_for_ever() {
        // A class that shows the square as it is for x < X0 and 5 units (100 px) to the right
        // beyond: every edge across x = X0 jumps, and halving it leaves a half that still does.
        // Halving every edge that jumps makes 586 triangles here (759 solves) in 10 rounds;
        // leaving them whole, 50 (111 solves: the edges split until their images jump).
        const X0: f64 = 0.3;
        let (pos, tris) = square();
        let jump = |_c: usize, p: DVec3, _near: Hint| Some(if p.x < X0 { p } else { p + 5.0 * DVec3::X });
        let a = adapt(&pos, &tris, &jump, 0.25);
        assert_conforming(&a.positions, &a.tris);
        assert!(
            a.tris.len() < 100,
            "{} triangles, {} solves",
            a.tris.len(),
            a.solves
        );
        // A smooth image as uneven as t^4 from one end (its midpoint a sixteenth of the way,
        // next to JUMP) is split.
        let uneven =
            |_c: usize, p: DVec3, _near: Hint| Some(DVec3::new(-2.0 + (p.x + 2.0).powi(4) / 64.0, p.y, p.z));
        let b = adapt(&pos, &tris, &uneven, 0.25);
        assert!(b.tris.len() > 50, "{} triangles", b.tris.len());
    }

    #[test]
    fn uniform_tessellation_bounds_the_edges_and_keeps_the_area() {
        let pos = [DVec3::ZERO, DVec3::X * 4.0, DVec3::Y * 2.0];
        let (p, _, t) = tessellate(&pos, &[[0.0, 0.0]; 3], &[[0, 1, 2]], 0.5, 1 << 20);
        assert!((area(&p, &t) - 4.0).abs() < 1e-12);
        for tri in &t {
            let [a, b, c] = tri.map(|i| p[i as usize]);
            assert!((b - a).length().max((c - b).length()).max((a - c).length()) <= 0.5 + 1e-12);
        }
    }

    #[test]
    fn adaptive_tessellation_splits_where_the_image_bends_and_opens_no_crack() {
        // A square in z = 5 seen from the origin; the "class" bends it by x^4, whose curvature grows
        // with x^2, so the edges far from x = 0 need more splitting.
        let (pos, tris) = square();
        let bend = |_c: usize, p: DVec3, _near: Hint| Some(DVec3::new(p.x, p.y + 0.05 * p.x.powi(4), p.z));
        let Adaptive {
            positions: p,
            tris: t,
            virtual_vertices: vp,
            ..
        } = adapt(&pos, &tris, &bend, 0.25);
        assert!(t.len() > 2, "no split");
        // The virtual vertices come with the vertices.
        assert_eq!(vp.len(), p.len());
        assert!(vp.iter().zip(&p).all(|(v, q)| v[0] == bend(0, *q, Hint::Cold)));
        assert!((area(&p, &t) - 16.0).abs() < 1e-9, "area {}", area(&p, &t));
        assert_conforming(&p, &t);
        // And where the bend is strong the triangles are smaller.
        let mean_x = |f: &dyn Fn(f64) -> bool| {
            let v: Vec<f64> = t
                .iter()
                .filter(|tri| f(tri.iter().map(|&i| p[i as usize].x).sum::<f64>() / 3.0))
                .map(|tri| area(&p, std::slice::from_ref(tri)))
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        assert!(mean_x(&|x| x.abs() > 1.5) < mean_x(&|x| x.abs() < 0.5));
    }

    #[test]
    fn a_class_that_shows_nowhere_near_a_split_is_not_solved_there() {
        // Class 0 bends the square and shows everywhere (the edges split for it); class 1 moves
        // it by a curve too but shows nowhere: it is solved at the given corners only, and each
        // new vertex takes the point of the coarse triangle's image, so that class 1 draws the
        // square as the unsplit triangles did.
        let (pos, tris) = square();
        let class_1_solves = std::sync::atomic::AtomicUsize::new(0);
        let map = |c: usize, p: DVec3, _near: Hint| {
            if c == 1 {
                class_1_solves.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            Some(match c {
                0 => DVec3::new(p.x, p.y + 0.05 * p.x.powi(4), p.z),
                _ => DVec3::new(p.x + 0.1 * p.y * p.y, p.y, p.z),
            })
        };
        let project = |v: DVec3| Some([100.0 * v.x / v.z, 100.0 * v.y / v.z]);
        for class_1_shows in [false, true] {
            class_1_solves.store(0, std::sync::atomic::Ordering::Relaxed);
            let a = adaptive(
                &pos,
                &[[0.0, 0.0]; 4],
                &tris,
                2,
                &map,
                &project,
                &|c, _| c == 0 || class_1_shows,
                0.25,
                1 << 20,
                10,
            );
            let n = a.positions.len();
            assert!(n > 4, "no split");
            // Class 1 solved at the four corners alone, where it shows nowhere.
            let by_adaptive = class_1_solves.swap(0, std::sync::atomic::Ordering::Relaxed);
            if class_1_shows {
                assert!(
                    by_adaptive >= n,
                    "class 1 solved {by_adaptive} times for {n} vertices"
                );
            } else {
                assert_eq!(
                    by_adaptive, 4,
                    "class 1 solved {by_adaptive} times for {n} vertices"
                );
            }
            for (q, v) in a.positions.iter().zip(&a.virtual_vertices) {
                assert_eq!(v[0], map(0, *q, Hint::Cold), "class 0 is solved everywhere");
                if class_1_shows {
                    assert_eq!(v[1], map(1, *q, Hint::Cold));
                    continue;
                }
                // The coarse triangle's image at q: q's barycentric weights in the original
                // triangle that holds it, applied to the corners' images (the map's linear part
                // and its corners' values agree there).
                let [b0, b1, b2] = if q.x >= q.y { [0, 1, 2] } else { [0, 2, 3] };
                let (p0, p1, p2) = (pos[b0], pos[b1], pos[b2]);
                let (e1, e2, d) = (p1 - p0, p2 - p0, *q - p0);
                let det = e1.x * e2.y - e1.y * e2.x;
                let (u, w) = ((d.x * e2.y - d.y * e2.x) / det, (e1.x * d.y - e1.y * d.x) / det);
                let m = |i: usize| map(1, pos[i], Hint::Cold).unwrap();
                let coarse = m(b0) + u * (m(b1) - m(b0)) + w * (m(b2) - m(b0));
                let got = v[1].unwrap();
                assert!(
                    (got - coarse).length() < 1e-12,
                    "{q:?}: {got:?}, the coarse image {coarse:?}"
                );
            }
        }
    }

    #[test]
    fn a_class_past_the_first_word_of_bits_splits_alone() {
        // 70 classes, only the 68th bends the square and shows: the edges split for it, every
        // other class is solved at the four corners alone.
        let (pos, tris) = square();
        let others = std::sync::atomic::AtomicUsize::new(0);
        let map = |c: usize, p: DVec3, _near: Hint| {
            if c != 67 {
                others.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                return Some(p);
            }
            Some(DVec3::new(p.x, p.y + 0.05 * p.x.powi(4), p.z))
        };
        let project = |v: DVec3| Some([100.0 * v.x / v.z, 100.0 * v.y / v.z]);
        let a = adaptive(
            &pos,
            &[[0.0, 0.0]; 4],
            &tris,
            70,
            &map,
            &project,
            &|c, _| c == 67,
            0.25,
            1 << 20,
            10,
        );
        assert!(a.positions.len() > 16, "{} vertices", a.positions.len());
        assert_eq!(others.load(std::sync::atomic::Ordering::Relaxed), 69 * 4);
        for (q, v) in a.positions.iter().zip(&a.virtual_vertices) {
            assert_eq!(v[67], map(67, *q, Hint::Cold));
        }
    }
}

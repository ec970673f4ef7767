//! Stage 10b — crossings: two curves that cross come out as two through-curves, and a stroke
//! that ends on another meets it at a straight T (not in the paper;
//! [`CornerParams::join_crossings`](crate::stages::corners::CornerParams::join_crossings) and
//! [`CornerParams::join_tees`](crate::stages::corners::CornerParams::join_tees), on by
//! default).
//!
//! Where two strokes cross, their band is an X, and the medial axis of an X forks twice: two
//! junctions `J1`, `J2` joined by a short bridge, each inside one of the two wider wedges (or,
//! when symmetric, one junction of degree 4). The partition then makes curves that turn at
//! the junctions: one longest path through both junctions and the other stroke cut in two
//! (a 2 %-noise crossing), or two paths that each turn back at one junction and the bridge
//! as a curve of its own (a 0.5 %-noise crossing, a Hershey X). Either way the strokes are
//! cut or wrongly joined, and they run through the junctions, which lie off both strokes in
//! the wedges (on the 2 %-noise crossing the junction was the largest error, 2.5 % of the
//! diagonal).
//!
//! **Recognising a crossing.** A *junction cluster* is a vertex where four curve edges meet,
//! or two vertices where three meet each, joined by one stretch of curve (the bridge) at most
//! `2·reach` long, with `reach = max(2h, r)` and `r` the largest inscribed radius at the
//! cluster (within about that of the junctions the curves are pulled into the wedges). Every
//! curve through the cluster is cut there; apart from the bridge the pieces must end at the
//! cluster four times (*slots*): four arms leading away, or loops that leave and come back
//! (the two loops of an 8 make four slots). On each slot's piece, `P` is the point at `reach`
//! from the cluster and the piece's direction is measured over the next `reach`. Two slots
//! continue each other when the chord between their `P`s follows both directions within
//! [`MAX_TURN_DEG`]; of the three ways to pair four slots, the one whose worst pair is
//! straightest is taken, if both its pairs continue and their chords cross.
//!
//! **Joining.** Each piece is cut back to its `P`s, and each pair of slots is joined through
//! `X`, the chords' intersection, a vertex the joined curves share; the junction region is
//! dropped. The curves are then traced from free ends through the pairs (an 8 becomes one
//! closed curve through `X` twice). Across the region both strokes are taken as straight: over
//! `2·reach` a stroke of radius of curvature `R` deviates `reach²/(2R)` from its chord. (With
//! `reach = max(3h, 2r)`, as at open ends, the 2 %-noise crossing's curved strokes were cut by
//! the chords: 0.0337 against 0.0133.) Clusters are joined one at a time, straightest first.
//!
//! **Tees** ([`join_tees`], after the crossings and after Stage 10b's links and spurs are
//! dropped; twenty-seventh session). Where one stroke ends on another (a Hershey T's stem on
//! its bar), the medial axis meets the bar at a junction pulled towards the stem, and the
//! paper's partition, taking the longest path first, runs the stem round a rounded corner
//! into one half of the bar and ends the other half at the junction, dipped towards the stem
//! (a 1 %-noise T: the bar's left half ended 0.015 below the bar, the stem bent over its last
//! 0.05). At a vertex where three curve edges meet, the three slots are found as for a
//! crossing; two of them continue each other (their chord within [`MAX_TURN_DEG`] of both
//! directions) and the third leaves at [`MIN_TEE_DEG`] or more to that chord. The bar's line
//! is fitted to the points of both its arms, the stem's to its own (total least squares over
//! `[reach, 3·reach]` of arc from the junction, within two noise widths or a cell of the
//! arm): the curves' vertices near a junction are bent towards it, and their chords put `X`
//! off the bar (the chord rule as for crossings left the 1 %-noise T at 0.0078, against
//! 0.0063 before; fitted, 0.0060). Where the lines meet between the bar's `P`s within `reach`
//! of the junction, the bar is joined through `X` and the stem ends there. Measured on the
//! session harness (492 runs): 7 better, 3 worse by over 10 %, topology unchanged: every
//! Hershey T draw better (a 1 %-noise draw among 130 % outliers 0.0079 → 0.0039, a 2 %-noise
//! one with 50 % 0.0128 → 0.0055, a 0.5 %-noise one 0.0050 → 0.0030), the three worse all
//! wrong in topology either way (the 2 %-noise `&` 0.0389 → 0.0455, whose outline's merged
//! bands make junctions that are no tees; `hello` among 130 % outliers 0.0991 → 0.1120). With
//! 30° instead of 60° the 0.5 %-noise `hello` got worse (0.0104 → 0.0129: a 35° fork where
//! two of its strokes meet, joined as a tee, made loops in the wedge) and the horse with 50 %
//! outliers (0.0422 → 0.0466).
//!
//! Anything else at a junction is left as the partition made it: three curves meeting with
//! no two continuing each other (a Y), and crossings at a shallow angle, whose junctions lie
//! farther apart than `2·reach` (the Hershey 8 with 1 % noise: a bridge of about 14 cells;
//! there the chords would cut the curved strokes by more than the junctions are off them).

use crate::geom::Point;
use crate::stages::projection::{CurveRef, CurveSet, Moments, PointIndex};

/// Largest angle between the chord joining two arms and the direction of either arm,
/// degrees.
pub const MAX_TURN_DEG: f64 = 30.0;

/// Joins the curves of `set` that cross (module docs). `radius` holds the inscribed radius
/// of each vertex (vertices beyond it count as `h`), `h` is the cell side. Returns the new
/// set and the number of crossings joined.
pub fn join_crossings(set: &CurveSet, radius: &[f64], h: f64) -> (CurveSet, usize) {
    let mut out = set.clone();
    let mut joined = 0;
    // Crossing points made here (incidence 4) are not junctions to join again.
    let made = set.vertices.len() as u32;
    // Each join removes one or two junction vertices: at most this many rounds.
    let rounds = out.incidence().iter().filter(|&&i| i >= 3).count();
    for _ in 0..rounds {
        let Some(best) = best_crossing(&out, radius, h, made) else {
            break;
        };
        apply(&mut out, best);
        joined += 1;
    }
    (out, joined)
}

/// Straightens the T-junctions of `set` (module docs, "Tees"): where three curve edges meet at
/// a vertex and two of its arms continue each other, those two are joined through `X`, the
/// point where the third arm's line meets their chord, and the third ends there. `radius`
/// and `h` as for [`join_crossings`]. Returns the new set and the number of tees joined.
pub fn join_tees(
    set: &CurveSet,
    radius: &[f64],
    h: f64,
    index: &PointIndex,
    width: f64,
) -> (CurveSet, usize) {
    let mut out = set.clone();
    let mut joined = 0;
    // Points made here (incidence 3) are not junctions to straighten again.
    let made = set.vertices.len() as u32;
    // Junctions with no tee: they stay so until a curve through them is replaced (the same
    // curves, points and radii give the same answer), and are not tried again before.
    let mut none = std::collections::HashSet::new();
    // Each pass joins, straightest first, the tees whose curves no straighter tee of the pass
    // replaces (a tee's answer depends only on the curves through its junction); one tee at
    // a time cost a pass over the set per tee (a comb of 453 tees: 3.3 s).
    loop {
        let mut found = tees(&out, radius, h, made, (index, width), &mut none);
        if found.is_empty() {
            break;
        }
        found.sort_by(|a, b| b.score.total_cmp(&a.score));
        let mut used = std::collections::HashSet::new();
        let chosen: Vec<Crossing> = found
            .into_iter()
            .filter(|k| {
                let free = k.replaced.iter().all(|c| !used.contains(c));
                if free {
                    used.extend(k.replaced.iter().copied());
                }
                free
            })
            .collect();
        let new_curves: usize = chosen.iter().map(|k| k.curves.len()).sum();
        joined += chosen.len();
        apply_all(&mut out, chosen);
        for c in &out.curves[out.curves.len() - new_curves..] {
            for v in &c.verts {
                none.remove(v);
            }
        }
    }
    (out, joined)
}

/// The tee at each vertex of incidence 3 below `made` that has one (the straightest of its
/// pairings); the others go into `none`.
fn tees(
    set: &CurveSet,
    radius: &[f64],
    h: f64,
    made: u32,
    (index, width): (&PointIndex, f64),
    none: &mut std::collections::HashSet<u32>,
) -> Vec<Crossing> {
    let inc = set.incidence();
    let at = Junctions::of(set, &inc);
    let pos = &set.vertices;
    let r_at = |v: u32| radius.get(v as usize).copied().unwrap_or(h).max(h);
    let cos_turn = MAX_TURN_DEG.to_radians().cos();
    let band = (2.0 * width).max(h);
    let mut found: Vec<Crossing> = Vec::new();
    for (v, _) in inc
        .iter()
        .enumerate()
        .filter(|(v, &i)| i == 3 && (*v as u32) < made)
    {
        let v = v as u32;
        if none.contains(&v) {
            continue;
        }
        let mut here: Option<Crossing> = None;
        let reach = (2.0 * h).max(r_at(v));
        let Some((pieces, 0, touched)) = cut(set, &at, &[v], 2.0 * reach) else {
            none.insert(v);
            continue;
        };
        let Some(slots) = slots_of(pos, &pieces, reach).filter(|s| s.len() == 3) else {
            none.insert(v);
            continue;
        };
        // The moments of the points along slot `k`'s arm, over [reach, 3·reach] of arc from
        // the junction (within `band` of its chord there), about the junction; each arm's
        // once, when a pairing first needs it.
        let origin = pos[v as usize];
        let fitted: [std::cell::OnceCell<Option<Moments>>; 3] = Default::default();
        let arm = |k: usize| -> Option<Moments> {
            *fitted[k].get_or_init(|| {
                let (piece, first, at, p, _) = slots[k];
                let verts = pieces[piece].oriented(first);
                let far = pos[verts[walk(pos, &verts, at, 2.0 * reach)?] as usize];
                let mut m = Moments::default();
                index.for_each_near(p.lerp(far, 0.5), 0.5 * p.dist(far) + band, |q| {
                    let c = q.closest_on_segment(p, far);
                    if c != p && c != far && q.dist(c) <= band {
                        m.add(q - origin);
                    }
                });
                Some(m)
            })
        };
        for (a, b, c) in [(0, 1, 2), (0, 2, 1), (1, 2, 0)] {
            let Some(chord) = (slots[b].3 - slots[a].3).normalized() else {
                continue;
            };
            let score = (-slots[a].4.dot(chord)).min(slots[b].4.dot(chord));
            if score < cos_turn || here.as_ref().is_some_and(|k| k.score >= score) {
                continue;
            }
            // The stem, at a clear angle to the bar.
            if slots[c].4.cross(chord).abs() < MIN_TEE_DEG.to_radians().sin() {
                continue;
            }
            // Lines fitted to the points: the bar's to both its arms' (taken as one straight
            // stroke across the junction), the stem's to its own; X where they meet.
            let (Some(ma), Some(mb), Some(mc)) = (arm(a), arm(b), arm(c)) else {
                continue;
            };
            let (Some((cb, nb, _)), Some((cs, ns, _))) = ((ma + mb).line(), mc.line()) else {
                continue;
            };
            let (pb, ps) = (origin + cb, origin + cs);
            let Some((u, _)) = segment_params(pb, pb + nb.perp(), ps, ps + ns.perp()) else {
                continue;
            };
            let x = pb + nb.perp() * u;
            // X between the bar's Ps, and near the junction.
            let along = (x - slots[a].3).dot(chord);
            if along <= 0.0 || along >= slots[a].3.dist(slots[b].3) || x.dist(origin) > reach {
                continue;
            }
            let mut mate = [0usize; 3];
            (mate[a], mate[b], mate[c]) = (b, a, c);
            here = Some(Crossing {
                replaced: touched.clone(),
                curves: trace(&pieces, &slots, &mate),
                x,
                score,
            });
        }
        match here {
            None => {
                none.insert(v);
            }
            Some(k) => found.push(k),
        }
    }
    found
}

/// Smallest angle between a tee's stem and its bar's chord, degrees: a shallower fork is a Y
/// or two strokes merging, whose wedge the bar's line would cut (module docs, "Tees").
pub const MIN_TEE_DEG: f64 = 60.0;

/// The curves through each junction vertex (incidence 3 or more) of a set, so that cutting at
/// a junction visits only its own curves: `join_tees` and `join_crossings` cut at every
/// junction in every round, and over every curve that cost O(junctions × vertices) a round (a
/// comb of 500 tees: Stage 10b 0.2 → 0.9 s, and Stage 14b's reruns 1.4 → 13.5 s).
struct Junctions(std::collections::HashMap<u32, Vec<usize>>);

impl Junctions {
    fn of(set: &CurveSet, inc: &[u32]) -> Self {
        let mut map: std::collections::HashMap<u32, Vec<usize>> = Default::default();
        for (ci, c) in set.curves.iter().enumerate() {
            for &v in &c.verts {
                if inc[v as usize] >= 3 {
                    let list = map.entry(v).or_default();
                    if list.last() != Some(&ci) {
                        list.push(ci);
                    }
                }
            }
        }
        Junctions(map)
    }

    fn curves(&self, v: u32) -> impl Iterator<Item = usize> + '_ {
        self.0.get(&v).into_iter().flatten().copied()
    }
}

/// A piece of a curve cut at a junction cluster: its vertices in curve order, and whether
/// its first and its last vertex lie in the cluster (*slots*, where it may be joined).
struct Piece {
    verts: Vec<u32>,
    segment: u32,
    slot_first: bool,
    slot_last: bool,
}

impl Piece {
    /// The piece's vertices from its first end (`first`) or from its last.
    fn oriented(&self, first: bool) -> Vec<u32> {
        if first {
            self.verts.clone()
        } else {
            self.verts.iter().rev().copied().collect()
        }
    }
}

/// A slot: piece, whether it is the piece's first end, the position of `P` in the piece
/// (counted from that end), `P`, and the piece's unit direction away from the cluster there.
type Slot = (usize, bool, usize, Point, Point);

/// A crossing found by [`best_crossing`]: the curves it replaces, the curves that replace
/// them (the crossing point as vertex `u32::MAX`), the point, and the score (cosine of the
/// worst turn).
struct Crossing {
    replaced: Vec<usize>,
    curves: Vec<CurveRef>,
    x: Point,
    score: f64,
}

/// Position in `verts` of the first vertex at least `reach` of arc from position `start`.
fn walk(pos: &[Point], verts: &[u32], start: usize, reach: f64) -> Option<usize> {
    let mut acc = 0.0;
    for k in start + 1..verts.len() {
        acc += pos[verts[k - 1] as usize].dist(pos[verts[k] as usize]);
        if acc >= reach {
            return Some(k);
        }
    }
    None
}

/// Intersection parameters `(s, t)` of the segments `p0 + s·(p1 − p0)` and `q0 + t·(q1 − q0)`,
/// if the lines are not parallel.
fn segment_params(p0: Point, p1: Point, q0: Point, q1: Point) -> Option<(f64, f64)> {
    let (u, v) = (p1 - p0, q1 - q0);
    let den = u.cross(v);
    if den.abs() < 1e-12 * u.norm() * v.norm() {
        return None;
    }
    let w = q0 - p0;
    Some((w.cross(v) / den, w.cross(u) / den))
}

/// Junction clusters of `set`: single vertices of incidence 4, and pairs of vertices of
/// incidence 3 that a curve joins within `bridge_max(u, v)` of arc.
fn clusters(set: &CurveSet, inc: &[u32], bridge_max: impl Fn(u32, u32) -> f64) -> Vec<Vec<u32>> {
    let pos = &set.vertices;
    let mut out: Vec<Vec<u32>> = Vec::new();
    for (v, &i) in inc.iter().enumerate() {
        if i == 4 {
            out.push(vec![v as u32]);
        }
    }
    for c in &set.curves {
        let n = c.verts.len();
        let m = if c.closed { n } else { n.saturating_sub(1) };
        // From every incidence-3 vertex of the curve, forwards to the next junction vertex.
        for k in 0..n {
            let u = c.verts[k];
            if inc[u as usize] != 3 {
                continue;
            }
            let mut acc = 0.0;
            for step in 1..=m {
                if !c.closed && k + step >= n {
                    break;
                }
                let (a, b) = (c.verts[(k + step - 1) % n], c.verts[(k + step) % n]);
                acc += pos[a as usize].dist(pos[b as usize]);
                if acc > bridge_max(u, b) {
                    break;
                }
                if inc[b as usize] >= 3 {
                    if inc[b as usize] == 3 && b != u {
                        let pair = vec![u.min(b), u.max(b)];
                        if !out.contains(&pair) {
                            out.push(pair);
                        }
                    }
                    break;
                }
            }
        }
    }
    out
}

/// Cuts every curve of `set` through `cluster` into pieces at the cluster's vertices:
/// `(pieces, bridges, curves cut)`, where bridges (pieces between two cluster vertices of at
/// most `bridge_max`) are counted and dropped. A piece that leaves the cluster and comes back
/// (a loop of an 8) is kept, with a slot at each end. `None` when a piece leaves and returns
/// to the same vertex.
fn cut(
    set: &CurveSet,
    at: &Junctions,
    cluster: &[u32],
    bridge_max: f64,
) -> Option<(Vec<Piece>, usize, Vec<usize>)> {
    let inside = |v: u32| cluster.contains(&v);
    let (mut pieces, mut bridges, mut touched) = (Vec::new(), 0, Vec::new());
    // Only the curves through the cluster's vertices, in curve order.
    let mut through: Vec<usize> = cluster.iter().flat_map(|v| at.curves(*v)).collect();
    through.sort_unstable();
    through.dedup();
    for ci in through {
        let c = &set.curves[ci];
        let Some(first) = c.verts.iter().position(|&v| inside(v)) else {
            continue;
        };
        touched.push(ci);
        // The curve as an open sequence; a closed one starts and ends at a cluster vertex.
        let seq: Vec<u32> = if c.closed {
            let mut s: Vec<u32> = c.verts[first..]
                .iter()
                .chain(&c.verts[..first])
                .copied()
                .collect();
            s.push(c.verts[first]);
            s
        } else {
            c.verts.clone()
        };
        let cuts: Vec<usize> = (0..seq.len()).filter(|&k| inside(seq[k])).collect();
        let mut bounds = Vec::with_capacity(cuts.len() + 2);
        if cuts[0] > 0 {
            bounds.push(0);
        }
        bounds.extend_from_slice(&cuts);
        if *cuts.last()? < seq.len() - 1 {
            bounds.push(seq.len() - 1);
        }
        for w in bounds.windows(2) {
            let piece = &seq[w[0]..=w[1]];
            let (a, b) = (piece[0], piece[piece.len() - 1]);
            let (slot_first, slot_last) = (inside(a), inside(b));
            if slot_first && slot_last {
                if a == b {
                    return None;
                }
                if set.length_of(piece) <= bridge_max {
                    bridges += 1;
                    continue;
                }
            }
            pieces.push(Piece {
                verts: piece.to_vec(),
                segment: c.segment,
                slot_first,
                slot_last,
            });
        }
    }
    Some((pieces, bridges, touched))
}

/// The curves made by joining `pieces` through the crossing (vertex `u32::MAX`) where slot
/// `k` of `slots` is paired with slot `mate[k]` (with itself: the piece ends at the crossing,
/// a tee's stem): each piece is cut back to the `P`s of its slots, and traced from a free end
/// (or, for a cycle of pieces, from any piece) through its mates.
fn trace(pieces: &[Piece], slots: &[Slot], mate: &[usize]) -> Vec<CurveRef> {
    let slot_of =
        |piece: usize, first: bool| slots.iter().position(|s| s.0 == piece && s.1 == first);
    // A piece's vertices between its slots' Ps, oriented from end `from_first`.
    let trimmed = |k: usize, from_first: bool| -> Vec<u32> {
        let p = &pieces[k];
        let n = p.verts.len();
        let lo = slot_of(k, true).map_or(0, |s| slots[s].2);
        let hi = slot_of(k, false).map_or(n - 1, |s| n - 1 - slots[s].2);
        let mut v = p.verts[lo..=hi].to_vec();
        if !from_first {
            v.reverse();
        }
        v
    };
    let mut done = vec![false; pieces.len()];
    let mut out = Vec::new();
    // Free ends first (open curves), then what is left (closed cycles).
    let starts: Vec<(usize, bool)> = (0..pieces.len())
        .flat_map(|k| {
            let p = &pieces[k];
            let mut s = Vec::new();
            if !p.slot_first {
                s.push((k, true));
            }
            if !p.slot_last {
                s.push((k, false));
            }
            s
        })
        .chain((0..pieces.len()).map(|k| (k, true)))
        .collect();
    for (k0, from_first0) in starts {
        if done[k0] {
            continue;
        }
        // A walk that starts at a slot goes round a cycle of pieces.
        let closed = if from_first0 {
            pieces[k0].slot_first
        } else {
            pieces[k0].slot_last
        };
        let mut verts = Vec::new();
        let (mut k, mut from_first) = (k0, from_first0);
        loop {
            done[k] = true;
            verts.extend(trimmed(k, from_first));
            // The end where the walk leaves the piece.
            let Some(s) = slot_of(k, !from_first) else {
                break;
            };
            verts.push(u32::MAX);
            let t = mate[s];
            (k, from_first) = (slots[t].0, slots[t].1);
            if done[k] {
                break;
            }
        }
        let segment = pieces[k0].segment;
        out.push(CurveRef {
            segment,
            verts,
            closed,
        });
    }
    out
}

/// The slots of `pieces`, each with its `P` at `reach` into the piece and the direction over
/// the next `reach`; `None` where a piece is too short for its slots (a piece with two must
/// be long enough for both).
fn slots_of(pos: &[Point], pieces: &[Piece], reach: f64) -> Option<Vec<Slot>> {
    let mut slots: Vec<Slot> = Vec::new();
    for (k, piece) in pieces.iter().enumerate() {
        let n = piece.verts.len();
        let mut used = 0;
        for first in [true, false] {
            if !(if first {
                piece.slot_first
            } else {
                piece.slot_last
            }) {
                continue;
            }
            let verts = piece.oriented(first);
            let (p, far, pp, dir) = walk(pos, &verts, 0, reach).and_then(|p| {
                let far = walk(pos, &verts, p, reach)?;
                let (pp, pf) = (pos[verts[p] as usize], pos[verts[far] as usize]);
                Some((p, far, pp, (pf - pp).normalized()?))
            })?;
            used += far;
            slots.push((k, first, p, pp, dir));
        }
        if used >= n {
            return None;
        }
    }
    Some(slots)
}

/// The straightest crossing of `set`, if any, among clusters of vertices below `made`.
fn best_crossing(set: &CurveSet, radius: &[f64], h: f64, made: u32) -> Option<Crossing> {
    let inc = set.incidence();
    let at = Junctions::of(set, &inc);
    let pos = &set.vertices;
    let r_at = |v: u32| radius.get(v as usize).copied().unwrap_or(h).max(h);
    let reach_of = |u: u32, v: u32| (2.0 * h).max(r_at(u).max(r_at(v)));
    let cos_turn = MAX_TURN_DEG.to_radians().cos();
    let mut best: Option<Crossing> = None;
    for cluster in clusters(set, &inc, |u, v| 2.0 * reach_of(u, v)) {
        if cluster.iter().any(|&v| v >= made) {
            continue;
        }
        let reach = cluster.iter().map(|&v| reach_of(v, v)).fold(0.0, f64::max);
        let Some((pieces, bridges, touched)) = cut(set, &at, &cluster, 2.0 * reach) else {
            continue;
        };
        if bridges + 1 != cluster.len() {
            continue;
        }
        let Some(slots) = slots_of(pos, &pieces, reach).filter(|s| s.len() == 4) else {
            continue;
        };
        // How well slot j continues slot i through the cluster: the worse of the chord's turns.
        let turn = |i: usize, j: usize| -> Option<f64> {
            let chord = (slots[j].3 - slots[i].3).normalized()?;
            Some((-slots[i].4.dot(chord)).min(slots[j].4.dot(chord)))
        };
        for [(a, b), (c, d)] in [[(0, 1), (2, 3)], [(0, 2), (1, 3)], [(0, 3), (1, 2)]] {
            let (Some(s1), Some(s2)) = (turn(a, b), turn(c, d)) else {
                continue;
            };
            let score = s1.min(s2);
            if score < cos_turn || best.as_ref().is_some_and(|b| b.score >= score) {
                continue;
            }
            let Some((s, t)) = segment_params(slots[a].3, slots[b].3, slots[c].3, slots[d].3)
            else {
                continue;
            };
            if !(0.0..=1.0).contains(&s) || !(0.0..=1.0).contains(&t) {
                continue;
            }
            let mut mate = [0usize; 4];
            for (i, j) in [(a, b), (c, d)] {
                mate[i] = j;
                mate[j] = i;
            }
            best = Some(Crossing {
                replaced: touched.clone(),
                curves: trace(&pieces, &slots, &mate),
                x: slots[a].3.lerp(slots[b].3, s),
                score,
            });
        }
    }
    best
}

/// Replaces the curves through the crossing's cluster by its two through-curves.
fn apply(set: &mut CurveSet, k: Crossing) {
    apply_all(set, vec![k]);
}

/// [`apply`] for crossings (or tees) that replace disjoint sets of curves: the curves left in
/// their order, then each one's new curves.
fn apply_all(set: &mut CurveSet, ks: Vec<Crossing>) {
    let replaced: std::collections::HashSet<usize> =
        ks.iter().flat_map(|k| k.replaced.iter().copied()).collect();
    let mut curves: Vec<CurveRef> = set
        .curves
        .iter()
        .enumerate()
        .filter(|(ci, _)| !replaced.contains(ci))
        .map(|(_, c)| c.clone())
        .collect();
    for k in ks {
        let x = set.vertices.len() as u32;
        set.vertices.push(k.x);
        for mut c in k.curves {
            for v in &mut c.verts {
                if *v == u32::MAX {
                    *v = x;
                }
            }
            // Two arms that meet again at their far ends make a loop.
            if !c.closed && c.verts.len() >= 4 && c.verts[0] == c.verts[c.verts.len() - 1] {
                c.verts.pop();
                c.closed = true;
            }
            curves.push(c);
        }
    }
    set.curves = curves;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cell side and inscribed radius of the test sets: `reach` = 0.02, bridges up to 0.04.
    const H: f64 = 0.01;
    const R: f64 = 0.02;

    /// Builds a set from polylines (points equal to an earlier one reuse its vertex).
    fn set_of(lines: &[Vec<Point>]) -> CurveSet {
        let mut vertices: Vec<Point> = Vec::new();
        let mut curves = Vec::new();
        for line in lines {
            let verts = line
                .iter()
                .map(
                    |&p| match vertices.iter().position(|&q| q.dist(p) < 1e-12) {
                        Some(k) => k as u32,
                        None => {
                            vertices.push(p);
                            (vertices.len() - 1) as u32
                        }
                    },
                )
                .collect();
            curves.push(CurveRef {
                segment: 0,
                verts,
                closed: false,
            });
        }
        CurveSet { vertices, curves }
    }

    /// Points from `from` along the unit direction of `dir`, 0.01 apart, `len` long
    /// (`from` included).
    fn arm(from: Point, dir: Point, len: f64) -> Vec<Point> {
        let d = dir.normalized().unwrap();
        (0..=(len / 0.01).round() as usize)
            .map(|k| from + d * (0.01 * k as f64))
            .collect()
    }

    /// Points from `a` to `b` about 0.01 apart, both included.
    fn seg(a: Point, b: Point) -> Vec<Point> {
        let n = ((a.dist(b) / 0.01).round() as usize).max(1);
        (0..=n).map(|k| a.lerp(b, k as f64 / n as f64)).collect()
    }

    /// `a` then `b` without repeating their shared point (`a` ends where `b` starts).
    fn then(a: Vec<Point>, b: Vec<Point>) -> Vec<Point> {
        assert!(a[a.len() - 1].dist(b[0]) < 1e-12);
        a.into_iter().chain(b.into_iter().skip(1)).collect()
    }

    fn rev(mut a: Vec<Point>) -> Vec<Point> {
        a.reverse();
        a
    }

    #[test]
    fn a_tee_is_straightened_on_its_points() {
        // A T (bar y = 0.6 from x = 0.2 to 0.8, stem x = 0.5 down to 0.2) sampled with a
        // small jitter, and the curves a partition makes of it: the stem turning into the
        // right half of the bar at a junction pulled off both strokes to (0.49, 0.585), the
        // left half ending there. The bar comes out one curve through X at (0.5, 0.6), the
        // stem ending at X.
        let p = Point::new;
        let mut pts = Vec::new();
        for k in 0..=600 {
            let f = k as f64 / 600.0;
            let jitter = 0.003 * if k % 2 == 0 { 1.0 } else { -1.0 };
            pts.push(p(0.2 + 0.6 * f, 0.6 + jitter));
            if f > 0.02 {
                pts.push(p(0.5 + jitter, 0.6 - 0.4 * f));
            }
        }
        let (g, c) = crate::test_util::indexed(&pts);
        let index = PointIndex::new(&pts, &g, &c);
        let j = p(0.49, 0.585);
        let stem_and_right = then(
            then(seg(p(0.5, 0.2), p(0.5, 0.57)), seg(p(0.5, 0.57), j)),
            then(seg(j, p(0.51, 0.6)), seg(p(0.51, 0.6), p(0.8, 0.6))),
        );
        let left = then(seg(p(0.2, 0.6), p(0.47, 0.6)), seg(p(0.47, 0.6), j));
        let set = set_of(&[stem_and_right, left]);
        let (out, joined) = join_tees(&set, &[], H, &index, 0.005);
        assert_eq!(joined, 1);
        out.validate("tees").unwrap();
        let inc = out.incidence();
        let x = (0..out.vertices.len()).find(|&v| inc[v] == 3).unwrap();
        let xp = out.vertices[x];
        assert!(xp.dist(p(0.5, 0.6)) < 0.002, "{xp:?}");
        let ends = |c: &CurveRef| {
            (
                out.vertices[c.verts[0] as usize],
                out.vertices[*c.verts.last().unwrap() as usize],
            )
        };
        let bar = out
            .curves
            .iter()
            .find(|c| {
                let (a, b) = ends(c);
                a.dist(p(0.2, 0.6)).min(b.dist(p(0.2, 0.6))) < 1e-9
                    && a.dist(p(0.8, 0.6)).min(b.dist(p(0.8, 0.6))) < 1e-9
            })
            .expect("the bar as one curve");
        assert!(bar.verts.contains(&(x as u32)));
        let stem = out.curves.iter().find(|c| !std::ptr::eq(*c, bar)).unwrap();
        let (a, b) = ends(stem);
        assert!(a.dist(xp).min(b.dist(xp)) < 1e-12);
        // A fork whose third arm leaves at 40° to the others' line is a Y: left alone.
        let fork = then(seg(p(0.2, 0.6), p(0.47, 0.6)), seg(p(0.47, 0.6), j));
        let y_arm = then(seg(j, p(0.51, 0.6)), seg(p(0.51, 0.6), p(0.8, 0.6)));
        let branch = seg(j, j + p(0.766, -0.643) * 0.3);
        let y = set_of(&[then(fork, y_arm), branch]);
        assert_eq!(join_tees(&y, &[], H, &index, 0.005).1, 0);
    }

    /// The four arms of an X whose medial axis forks at `(∓0.015, 0)`: up-left, down-left
    /// from the left junction, up-right, down-right from the right one.
    fn x_arms() -> [Vec<Point>; 4] {
        let (j1, j2) = (Point::new(-0.015, 0.0), Point::new(0.015, 0.0));
        [
            arm(j1, Point::new(-1.0, 1.0), 0.3),
            arm(j1, Point::new(-1.0, -1.0), 0.3),
            arm(j2, Point::new(1.0, 1.0), 0.3),
            arm(j2, Point::new(1.0, -1.0), 0.3),
        ]
    }

    /// Checks that `out` is two open curves crossing at one shared vertex near the origin,
    /// one from the up-left arm's end to the down-right arm's, one from down-left to up-right.
    fn assert_two_through_curves(out: &CurveSet) {
        out.validate("test").unwrap();
        assert_eq!(out.curves.len(), 2, "{:?}", out.curves);
        let inc = out.incidence();
        let shared: Vec<usize> = (0..inc.len()).filter(|&v| inc[v] == 4).collect();
        assert_eq!(shared.len(), 1);
        assert!(
            out.vertices[shared[0]].norm() < 1e-9,
            "{:?}",
            out.vertices[shared[0]]
        );
        let [ul, dl, ur, dr] = x_arms().map(|a| a[a.len() - 1]);
        let mut ends: Vec<[Point; 2]> = out
            .curves
            .iter()
            .map(|c| {
                assert!(!c.closed);
                let (a, b) = (c.verts[0], c.verts[c.verts.len() - 1]);
                [out.vertices[a as usize], out.vertices[b as usize]]
            })
            .collect();
        for e in &mut ends {
            if e[0].x > e[1].x {
                e.swap(0, 1);
            }
        }
        ends.sort_by(|a, b| b[0].y.total_cmp(&a[0].y));
        assert!(
            ends[0][0].dist(ul) < 1e-12 && ends[0][1].dist(dr) < 1e-12,
            "{ends:?}"
        );
        assert!(
            ends[1][0].dist(dl) < 1e-12 && ends[1][1].dist(ur) < 1e-12,
            "{ends:?}"
        );
    }

    fn radius(set: &CurveSet) -> Vec<f64> {
        vec![R; set.vertices.len()]
    }

    #[test]
    fn a_stroke_cut_in_two_at_the_forks_is_joined_through() {
        // The longest path runs up-left → J1 → J2 → down-right; the other stroke is cut in
        // two curves ending at J1 and J2.
        let [ul, dl, ur, dr] = x_arms();
        let bridge = arm(Point::new(-0.015, 0.0), Point::new(1.0, 0.0), 0.03);
        let set = set_of(&[then(then(rev(ul), bridge), dr), rev(dl), ur]);
        let (out, n) = join_crossings(&set, &radius(&set), H);
        assert_eq!(n, 1);
        assert_two_through_curves(&out);
    }

    #[test]
    fn curves_turning_back_at_the_forks_are_re_paired() {
        // Each long curve turns at one junction and the bridge is a curve of its own.
        let [ul, dl, ur, dr] = x_arms();
        let bridge = arm(Point::new(-0.015, 0.0), Point::new(1.0, 0.0), 0.03);
        let set = set_of(&[then(rev(ul), dl), then(rev(ur), dr), bridge]);
        let (out, n) = join_crossings(&set, &radius(&set), H);
        assert_eq!(n, 1);
        assert_two_through_curves(&out);
    }

    #[test]
    fn a_degree_four_junction_is_joined_through() {
        let o = Point::ZERO;
        let d = [(-1.0, 1.0), (-1.0, -1.0), (1.0, 1.0), (1.0, -1.0)];
        let [ul, dl, ur, dr] = d.map(|(x, y)| arm(o, Point::new(x, y), 0.3));
        let set = set_of(&[then(rev(ul), ur), then(rev(dl), dr)]);
        let (out, n) = join_crossings(&set, &radius(&set), H);
        assert_eq!(n, 1);
        out.validate("test").unwrap();
        assert_eq!(out.curves.len(), 2);
        // Up-left now continues down-right.
        let ends: Vec<f64> = out
            .curves
            .iter()
            .map(|c| {
                let (a, b) = (c.verts[0] as usize, c.verts[c.verts.len() - 1] as usize);
                out.vertices[a].y * out.vertices[b].y
            })
            .collect();
        assert!(ends.iter().all(|&p| p < 0.0), "{ends:?}");
    }

    #[test]
    fn the_loops_of_an_eight_become_one_closed_curve_through_the_crossing() {
        // One closed curve J1 → top loop → J2 → bottom loop → J1, the bridge J1–J2 a curve of
        // its own: the crossing strokes (up-left to down-right and down-left to up-right) make
        // one closed curve through the crossing point twice.
        let [ul, dl, ur, dr] = x_arms();
        let end = |a: &Vec<Point>| a[a.len() - 1];
        let lift = |p: Point, dy: f64| Point::new(p.x, p.y + dy);
        let (a, b) = (lift(end(&ul), 0.2), lift(end(&ur), 0.2));
        let top = then(
            then(
                then(then(ul.clone(), seg(end(&ul), a)), seg(a, b)),
                seg(b, end(&ur)),
            ),
            rev(ur.clone()),
        );
        let (c, d) = (lift(end(&dr), -0.2), lift(end(&dl), -0.2));
        let bottom = then(
            then(
                then(then(dr.clone(), seg(end(&dr), c)), seg(c, d)),
                seg(d, end(&dl)),
            ),
            rev(dl.clone()),
        );
        let eight = then(top, bottom);
        let bridge = arm(Point::new(-0.015, 0.0), Point::new(1.0, 0.0), 0.03);
        let mut set = set_of(&[eight, bridge]);
        // The first polyline starts and ends at J1: make it a closed curve.
        let c = &mut set.curves[0];
        assert_eq!(c.verts[0], c.verts[c.verts.len() - 1]);
        c.verts.pop();
        c.closed = true;
        let (out, n) = join_crossings(&set, &radius(&set), H);
        assert_eq!(n, 1);
        out.validate("test").unwrap();
        assert_eq!(out.curves.len(), 1, "{:?}", out.curves);
        let c = &out.curves[0];
        assert!(c.closed);
        let x = out.vertices.len() as u32 - 1;
        assert!(out.vertices[x as usize].norm() < 1e-9);
        assert_eq!(c.verts.iter().filter(|&&v| v == x).count(), 2);
    }

    #[test]
    fn t_junctions_bends_and_far_junctions_are_left_alone() {
        let o = Point::ZERO;
        // A T: one curve ending on another.
        let t = set_of(&[
            then(
                rev(arm(o, Point::new(-1.0, 0.0), 0.3)),
                arm(o, Point::new(1.0, 0.0), 0.3),
            ),
            arm(o, Point::new(0.0, -1.0), 0.3),
        ]);
        assert_eq!(join_crossings(&t, &radius(&t), H).1, 0);
        // Four arms on one side: no pairing runs straight through.
        let fan: Vec<Vec<Point>> = [0.0f64, 40.0, 80.0, 120.0]
            .iter()
            .map(|a| {
                arm(
                    o,
                    Point::new(a.to_radians().cos(), a.to_radians().sin()),
                    0.3,
                )
            })
            .collect();
        let fan = set_of(&[
            then(rev(fan[0].clone()), fan[1].clone()),
            then(rev(fan[2].clone()), fan[3].clone()),
        ]);
        assert_eq!(join_crossings(&fan, &radius(&fan), H).1, 0);
        // An X whose forks lie farther apart than two reaches: two T-like junctions.
        let (j1, j2) = (Point::new(-0.05, 0.0), Point::new(0.05, 0.0));
        let bridge = arm(j1, Point::new(1.0, 0.0), 0.1);
        let far = set_of(&[
            then(
                then(rev(arm(j1, Point::new(-1.0, 1.0), 0.3)), bridge),
                arm(j2, Point::new(1.0, -1.0), 0.3),
            ),
            rev(arm(j1, Point::new(-1.0, -1.0), 0.3)),
            arm(j2, Point::new(1.0, 1.0), 0.3),
        ]);
        assert_eq!(join_crossings(&far, &radius(&far), H).1, 0);
    }
}

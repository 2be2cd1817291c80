//! Collision detection for the static geom pairs: a bounding-sphere test, then MuJoCo's analytic
//! colliders for planes, spheres and capsules, with its margins, contact points and frames.
//!
//! Conventions (each checked against MuJoCo's contacts in `tests/native_contacts.rs`):
//! - the normal points from geom 1 to geom 2; `dist` is the signed surface distance and `pos`
//!   the midpoint between the surfaces;
//! - a contact is kept while `dist ≤ margin + gap` and acts while `dist < margin`;
//! - a plane–capsule pair is two plane–sphere tests at the capsule's end points, each frame's
//!   first tangent along the capsule's axis;
//! - capsule–capsule is one contact at the closest points of the segments, or, when the axes are
//!   parallel to within `|a×b|² ≤ 1e-8 |a|²|b|²`, two contacts at the ends of their overlap;
//! - a frame without a preferred tangent takes `(0, 1, 0)`, or `(0, 0, 1)` when the normal is
//!   within 60° of the y axis, orthogonalised against the normal.

use super::data::{Contact, NativeData};
use super::math::*;
use super::model::{Collider, NativeModel};

/// The geometry of a contact before its frame is completed.
struct Touch {
    dist: f64,
    pos: V3,
    normal: V3,
    /// A preferred first tangent (zero: none).
    tangent: V3,
}

/// Finds every contact of the current geom frames into `d.contacts` (rows are made later).
pub(crate) fn collide(m: &NativeModel, d: &mut NativeData) {
    d.contacts.clear();
    for (p, pair) in m.pairs.iter().enumerate() {
        let (g1, g2) = (pair.geom1, pair.geom2);
        let reach = pair.margin + pair.gap;
        let (c1, c2) = (d.geom_xpos[g1], d.geom_xpos[g2]);
        // Bounding spheres: a plane by the signed distance of the other's centre.
        let apart = match pair.collider {
            Collider::PlaneSphere | Collider::PlaneCapsule => dot(sub(c2, c1), column(&d.geom_xmat[g1], 2)) > reach + m.geom_rbound[g2],
            _ => norm(sub(c2, c1)) > reach + m.geom_rbound[g1] + m.geom_rbound[g2],
        };
        if apart {
            continue;
        }
        let (mat1, mat2) = (d.geom_xmat[g1], d.geom_xmat[g2]);
        let (s1, s2) = (m.geom_size[g1], m.geom_size[g2]);
        let mut touches: [Option<Touch>; 2] = [None, None];
        match pair.collider {
            Collider::PlaneSphere => touches[0] = plane_sphere(c1, &mat1, c2, s2[0], reach),
            Collider::PlaneCapsule => {
                let axis = column(&mat2, 2);
                for (k, end) in [add_scaled(c2, axis, s2[1]), add_scaled(c2, axis, -s2[1])].into_iter().enumerate() {
                    touches[k] = plane_sphere(c1, &mat1, end, s2[0], reach).map(|t| Touch { tangent: axis, ..t });
                }
            }
            Collider::SphereSphere => touches[0] = sphere_sphere(c1, &mat1, s1[0], c2, &mat2, s2[0], reach),
            Collider::SphereCapsule => {
                let axis = column(&mat2, 2);
                let along = dot(axis, sub(c1, c2)).clamp(-s2[1], s2[1]);
                touches[0] = sphere_sphere(c1, &mat1, s1[0], add_scaled(c2, axis, along), &mat2, s2[0], reach);
            }
            Collider::CapsuleCapsule => touches = capsule_capsule(c1, &mat1, s1, c2, &mat2, s2, reach),
        }
        for t in touches.into_iter().flatten() {
            d.contacts.push(Contact {
                geom: [g1, g2],
                pair: p,
                dist: t.dist,
                pos: t.pos,
                frame: frame(t.normal, t.tangent),
                efc_address: None,
            });
        }
    }
}

/// The contact frame: rows normal, first tangent (the preferred one, or MuJoCo's default axis
/// when it is shorter than ½), second tangent = normal × first.
fn frame(normal: V3, tangent: V3) -> M3 {
    let (n, _) = normalize(normal);
    let seed = if dot(tangent, tangent) < 0.25 {
        if n[1].abs() < 0.5 {
            [0.0, 1.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        }
    } else {
        tangent
    };
    let (t1, _) = normalize(sub(seed, scale(n, dot(n, seed))));
    let t2 = cross(n, t1);
    [n[0], n[1], n[2], t1[0], t1[1], t1[2], t2[0], t2[1], t2[2]]
}

/// A sphere of radius `r` at `c` against the plane through `p` with normal `mat`'s z axis.
fn plane_sphere(p: V3, mat: &M3, c: V3, r: f64, reach: f64) -> Option<Touch> {
    let normal = column(mat, 2);
    let centre = dot(sub(c, p), normal);
    if centre > reach + r {
        return None;
    }
    let dist = centre - r;
    Some(Touch { dist, pos: add_scaled(c, normal, -dist / 2.0 - r), normal, tangent: [0.0; 3] })
}

/// Two spheres; coincident centres take the normal `z1 × z2` (or `(1, 0, 0)`).
fn sphere_sphere(c1: V3, mat1: &M3, r1: f64, c2: V3, mat2: &M3, r2: f64, reach: f64) -> Option<Touch> {
    let gap = sub(c2, c1);
    let far = reach + r1 + r2;
    if dot(gap, gap) > far * far {
        return None;
    }
    let (mut normal, length) = normalize(gap);
    if length < MIN_VAL {
        normal = normalize(cross(column(mat1, 2), column(mat2, 2))).0;
    }
    let dist = length - r1 - r2;
    Some(Touch { dist, pos: add_scaled(c1, normal, r1 + dist / 2.0), normal, tangent: [0.0; 3] })
}

/// Two capsules (radius `s[0]`, half-length `s[1]` along their z axes).
fn capsule_capsule(c1: V3, mat1: &M3, s1: V3, c2: V3, mat2: &M3, s2: V3, reach: f64) -> [Option<Touch>; 2] {
    let (a1, a2) = (scale(column(mat1, 2), s1[1]), scale(column(mat2, 2), s2[1]));
    let (ma, mb, mc) = (dot(a1, a1), -dot(a1, a2), dot(a2, a2));
    let dif = sub(c1, c2);
    let (u, v) = (-dot(a1, dif), dot(a2, dif));
    let det = ma * mc - mb * mb;
    let touch = |p1: V3, p2: V3| sphere_sphere(p1, mat1, s1[0], p2, mat2, s2[0], reach);
    if det > 1e-8 * ma * mc {
        // Closest points of the segments c + x a, x ∈ [−1, 1]: the unconstrained minimiser, then
        // each coordinate clamped with the other re-minimised.
        let mut x1 = (mc * u - mb * v) / det;
        let mut x2 = (ma * v - mb * u) / det;
        if x1 > 1.0 {
            x1 = 1.0;
            x2 = (v - mb) / mc;
        } else if x1 < -1.0 {
            x1 = -1.0;
            x2 = (v + mb) / mc;
        }
        if x2 > 1.0 {
            x2 = 1.0;
            x1 = ((u - mb) / ma).clamp(-1.0, 1.0);
        } else if x2 < -1.0 {
            x2 = -1.0;
            x1 = ((u + mb) / ma).clamp(-1.0, 1.0);
        }
        return [touch(add_scaled(c1, a1, x1), add_scaled(c2, a2, x2)), None];
    }
    // Parallel: the overlap of the two segments along capsule 1's axis. Each end of it is either
    // an end of capsule 1 (paired with its closest point on capsule 2) or an end of capsule 2
    // (paired with its closest point on capsule 1). Without overlap both ends are the same pair
    // of nearest end points, and MuJoCo then reports that contact twice.
    let (ends2, along) = {
        let (e_plus, e_minus) = (add(c2, a2), sub(c2, a2));
        let (t_plus, t_minus) = (dot(a1, sub(e_plus, c1)) / ma, dot(a1, sub(e_minus, c1)) / ma);
        if t_plus <= t_minus {
            ([e_plus, e_minus], [t_plus, t_minus])
        } else {
            ([e_minus, e_plus], [t_minus, t_plus])
        }
    };
    let on1 = |p: V3| add_scaled(c1, a1, (dot(a1, sub(p, c1)) / ma).clamp(-1.0, 1.0));
    let on2 = |p: V3| add_scaled(c2, a2, (dot(a2, sub(p, c2)) / mc).clamp(-1.0, 1.0));
    let low = if along[0] > -1.0 {
        (on1(ends2[0]), ends2[0])
    } else {
        let p = sub(c1, a1);
        (p, on2(p))
    };
    let high = if along[1] < 1.0 {
        (on1(ends2[1]), ends2[1])
    } else {
        let p = add(c1, a1);
        (p, on2(p))
    };
    [touch(low.0, low.1), touch(high.0, high.1)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rotation whose z column is `axis` (all a capsule's collider reads of its frame): the
    /// contact frame's rows `(axis, t₁, t₂)` as the columns `(t₁, t₂, axis)`.
    fn frame_with_z(axis: V3) -> M3 {
        let rows = frame(axis, [0.0; 3]);
        std::array::from_fn(|k| rows[((k % 3 + 1) % 3) * 3 + k / 3])
    }

    /// The capsule–capsule collider against MuJoCo's contacts for 600 random pairs of
    /// `tests/golden/capsule_pairs.json` (`python scripts/mujoco_reference.py`), a third of them
    /// nearly parallel and a third nearly anti-parallel, most of them touching: the same number of contacts, and each
    /// contact's distance, point and normal to 1e-12.
    #[test]
    fn capsule_pairs_match_mujoco() {
        let path = format!("{}/../tests/golden/capsule_pairs.json", env!("CARGO_MANIFEST_DIR"));
        let golden: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let v3 = |v: &serde_json::Value| -> V3 { std::array::from_fn(|k| v[k].as_f64().unwrap()) };
        let (mut pairs, mut two, mut contacts) = (0, 0, 0);
        for (k, pair) in golden["pairs"].as_array().unwrap().iter().enumerate() {
            let c = &pair["capsules"];
            let (p1, p2) = (v3(&c[0]["pos"]), v3(&c[1]["pos"]));
            let (m1, m2) = (frame_with_z(v3(&c[0]["axis"])), frame_with_z(v3(&c[1]["axis"])));
            let size = |i: usize| [c[i]["size"][0].as_f64().unwrap(), c[i]["size"][1].as_f64().unwrap(), 0.0];
            let mut ours: Vec<Touch> = capsule_capsule(p1, &m1, size(0), p2, &m2, size(1), 0.0).into_iter().flatten().collect();
            let theirs = pair["contacts"].as_array().unwrap();
            assert_eq!(ours.len(), theirs.len(), "pair {k}: {} contacts, MuJoCo {}", ours.len(), theirs.len());
            let key = |p: V3| (p[0], p[1], p[2]);
            ours.sort_by(|a, b| key(a.pos).partial_cmp(&key(b.pos)).unwrap());
            let mut theirs: Vec<(f64, V3, V3)> =
                theirs.iter().map(|t| (t["dist"].as_f64().unwrap(), v3(&t["pos"]), v3(&t["normal"]))).collect();
            theirs.sort_by(|a, b| key(a.1).partial_cmp(&key(b.1)).unwrap());
            for (o, (dist, pos, normal)) in ours.iter().zip(&theirs) {
                let e = (o.dist - dist).abs().max(norm(sub(o.pos, *pos))).max(norm(sub(o.normal, *normal)));
                assert!(
                    e < 1e-12,
                    "pair {k}: ours dist {} pos {:?} normal {:?}, MuJoCo {dist} {pos:?} {normal:?}",
                    o.dist,
                    o.pos,
                    o.normal
                );
            }
            pairs += 1;
            two += usize::from(theirs.len() == 2);
            contacts += theirs.len();
        }
        assert!(pairs == 600 && two >= 150 && contacts >= 400, "{pairs} pairs, {two} with two contacts");
        println!("{pairs} capsule pairs, {contacts} contacts, {two} pairs with two");
    }
}

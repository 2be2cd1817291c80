//! `cfrc_ext`: the external contact wrench on each body, from the contact impulses of the last
//! Rapier step, expressed like MuJoCo's (torque then force, at the body's reference point `c`, world axes).

use super::world::RapierWorld;
use rapier3d::prelude::*;
use rapier3d::utils::OrthonormalBasis;

impl RapierWorld {
    /// `cfrc_ext[b] = [torque about c (3), force (3)]` for every body (entry 0, the world, is zero).
    ///
    /// Forces are the last physics (sub)step's contact impulses divided by its length: normal and
    /// friction impulses, applied at the contact points. Zero before the first step.
    pub fn cfrc_ext(&self) -> Vec<[f64; 6]> {
        let n = self.bodies.len() + 1;
        let mut out = vec![[0.0; 6]; n];
        let dt = self.last_substep_dt();
        if dt <= 0.0 {
            return out;
        }
        let index_of = |h: RigidBodyHandle| self.bodies.iter().position(|b| b.handle == h).map(|i| i + 1);
        let reference = self.reference_points();
        for pair in self.narrow_phase().contact_pairs() {
            let (co1, co2) = (&self.colliders_set()[pair.collider1], &self.colliders_set()[pair.collider2]);
            let (b1, b2) = (co1.parent().and_then(index_of), co2.parent().and_then(index_of));
            for manifold in pair.manifolds() {
                let normal = manifold.data.normal;
                let [t0, t1] = normal.orthonormal_basis();
                for p in &manifold.points {
                    let imp = normal * p.data.impulse + t0 * p.data.tangent_impulse[0] + t1 * p.data.tangent_impulse[1];
                    if imp == Vector::ZERO {
                        continue;
                    }
                    let f2 = imp / dt as f32; // on collider 2; collider 1 receives the opposite
                    let point = *co1.position() * p.local_p1;
                    for (b, f) in [(b1, -f2), (b2, f2)] {
                        if let Some(b) = b {
                            let c = reference[b];
                            let r = glamx::DVec3::new(point.x as f64 - c[0], point.y as f64 - c[1], point.z as f64 - c[2]);
                            let f = glamx::DVec3::new(f.x as f64, f.y as f64, f.z as f64);
                            let t = r.cross(f);
                            for (k, v) in [t.x, t.y, t.z, f.x, f.y, f.z].into_iter().enumerate() {
                                out[b][k] += v;
                            }
                        }
                    }
                }
            }
        }
        out
    }
}

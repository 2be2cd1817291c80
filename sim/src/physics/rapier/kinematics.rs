//! Derived quantities in MuJoCo's definitions (`docs/TASKS.md#mujoco-conventions`), indexed like
//! MuJoCo's arrays: entry 0 is the world body (all zeros), then the bodies in MuJoCo's order.

use super::world::RapierWorld;
use rapier3d::prelude::*;

fn d3(v: Vector) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

impl RapierWorld {
    fn body_count(&self) -> usize {
        self.bodies.len() + 1
    }

    /// Body frame origins `xpos` (world axes).
    pub fn xpos(&self) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0; 3]; self.body_count()];
        for (i, b) in self.bodies.iter().enumerate() {
            out[i + 1] = d3(*self.bodies_set()[b.handle].position() * b.origin);
        }
        out
    }

    /// Body orientations `xquat` (w, x, y, z).
    pub fn xquat(&self) -> Vec<[f64; 4]> {
        let mut out = vec![[1.0, 0.0, 0.0, 0.0]; self.body_count()];
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.bodies_set()[b.handle].rotation();
            out[i + 1] = [r.w as f64, r.x as f64, r.y as f64, r.z as f64];
        }
        out
    }

    /// Body centres of mass `xipos`.
    pub fn xipos(&self) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0; 3]; self.body_count()];
        for (i, b) in self.bodies.iter().enumerate() {
            out[i + 1] = d3(self.bodies_set()[b.handle].center_of_mass());
        }
        out
    }

    /// Centre of mass of each body's subtree `subtree_com` (entry 0: the whole model).
    pub fn subtree_com(&self) -> Vec<[f64; 3]> {
        let n = self.body_count();
        let xi = self.xipos();
        let mut mass = vec![0.0; n];
        let mut moment = vec![[0.0; 3]; n];
        for (i, b) in self.bodies.iter().enumerate() {
            mass[i + 1] = b.mass;
            moment[i + 1] = [b.mass * xi[i + 1][0], b.mass * xi[i + 1][1], b.mass * xi[i + 1][2]];
        }
        // Bodies are in MuJoCo order: every parent comes before its children.
        let parents = self.parent_indices();
        for i in (1..n).rev() {
            let p = parents[i];
            mass[p] += mass[i];
            for k in 0..3 {
                moment[p][k] += moment[i][k];
            }
        }
        (0..n)
            .map(|i| if mass[i] > 0.0 { [moment[i][0] / mass[i], moment[i][1] / mass[i], moment[i][2] / mass[i]] } else { xi[i] })
            .collect()
    }

    /// Parent index of each body (MuJoCo indexing; the world is its own parent).
    pub(crate) fn parent_indices(&self) -> Vec<usize> {
        let c = &self.model().companion;
        let mut out = vec![0];
        for b in &c.body {
            out.push(c.body.iter().find(|p| p.name == b.parent).map_or(0, |p| p.index));
        }
        out
    }

    /// The point each body's `cinert`, `cvel` and `cfrc_ext` refer to: `subtree_com` of its
    /// top-level ancestor.
    pub(crate) fn reference_points(&self) -> Vec<[f64; 3]> {
        let sub = self.subtree_com();
        let mut out = vec![[0.0; 3]; self.body_count()];
        for (i, b) in self.bodies.iter().enumerate() {
            out[i + 1] = sub[b.root + 1];
        }
        out
    }

    /// `cinert`: `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz, m·(xipos − c), m]` about `c` in world axes.
    pub fn cinert(&self) -> Vec<[f64; 10]> {
        let c = self.reference_points();
        let xi = self.xipos();
        let mut out = vec![[0.0; 10]; self.body_count()];
        for (i, b) in self.bodies.iter().enumerate() {
            let rb = &self.bodies_set()[b.handle];
            let mp = rb.mass_properties().local_mprops;
            let rot = *rb.rotation() * mp.principal_inertia_local_frame;
            let r = glamx::DMat3::from_quat(glamx::DQuat::from_xyzw(rot.x as f64, rot.y as f64, rot.z as f64, rot.w as f64));
            let p = mp.principal_inertia();
            let diag = glamx::DMat3::from_diagonal(glamx::DVec3::new(p.x as f64, p.y as f64, p.z as f64));
            let mut inertia = r * diag * r.transpose();
            let m = b.mass;
            let d = glamx::DVec3::new(xi[i + 1][0] - c[i + 1][0], xi[i + 1][1] - c[i + 1][1], xi[i + 1][2] - c[i + 1][2]);
            // Parallel axis: I_c = I_com + m (|d|² 1 − d dᵀ).
            let shift =
                glamx::DMat3::from_diagonal(glamx::DVec3::splat(d.length_squared())) - glamx::DMat3::from_cols(d * d.x, d * d.y, d * d.z);
            inertia += shift * m;
            let col = |k: usize| inertia.col(k);
            out[i + 1] = [col(0).x, col(1).y, col(2).z, col(1).x, col(2).x, col(2).y, m * d.x, m * d.y, m * d.z, m];
        }
        out
    }

    /// `cvel`: `[angular velocity, linear velocity of the point c]`, world axes.
    pub fn cvel(&self) -> Vec<[f64; 6]> {
        let c = self.reference_points();
        let xi = self.xipos();
        let mb = self.multibody();
        let qdot = mb.generalized_velocity();
        let mut out = vec![[0.0; 6]; self.body_count()];
        for (i, b) in self.bodies.iter().enumerate() {
            let link = self.link_of(b.handle);
            let v = mb.body_jacobian(link) * qdot;
            let w = glamx::DVec3::new(v[3] as f64, v[4] as f64, v[5] as f64);
            let vcom = glamx::DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64);
            let r = glamx::DVec3::new(c[i + 1][0] - xi[i + 1][0], c[i + 1][1] - xi[i + 1][1], c[i + 1][2] - xi[i + 1][2]);
            let vc = vcom + w.cross(r);
            out[i + 1] = [w.x, w.y, w.z, vc.x, vc.y, vc.z];
        }
        out
    }

    /// RapierWorld positions of the model's sites.
    pub fn site_xpos(&self) -> Vec<[f64; 3]> {
        let c = &self.model().companion;
        let xpos = self.xpos();
        let xquat = self.xquat();
        c.site
            .iter()
            .map(|s| {
                let bi = c.body.iter().find(|b| b.name == s.body).map_or(0, |b| b.index);
                let q = xquat[bi];
                let rot = glamx::DQuat::from_xyzw(q[1], q[2], q[3], q[0]);
                let p = glamx::DVec3::from(xpos[bi]) + rot * glamx::DVec3::from(s.pos);
                [p.x, p.y, p.z]
            })
            .collect()
    }
}

impl RapierWorld {
    /// The lowest point of any body geom that can touch the floor (m): how far the model sinks
    /// into the ground (geoms that MuJoCo's filter keeps off the floor may pass through it).
    pub fn lowest_geom_point(&self) -> f64 {
        let floor = self.model().companion.geom.iter().find(|g| g.kind == crate::model::GeomType::Plane);
        let mut lowest = f64::INFINITY;
        for b in &self.bodies {
            for &ch in self.bodies_set()[b.handle].colliders() {
                let co = &self.colliders_set()[ch];
                let touches = floor.is_some_and(|f| {
                    let g = co.collision_groups();
                    (g.memberships.bits() & f.conaffinity) != 0 || (f.contype & g.filter.bits()) != 0
                });
                if touches {
                    lowest = lowest.min(co.compute_aabb().mins.z as f64);
                }
            }
        }
        lowest
    }
}

impl RapierWorld {
    /// Each body's mass, centre of mass in its link frame and inertia about it in body axes
    /// (row-major 3×3), as Rapier holds them.
    pub fn body_inertials(&self) -> Vec<(f64, [f64; 3], [f64; 9])> {
        self.bodies
            .iter()
            .map(|b| {
                let mp = self.bodies_set()[b.handle].mass_properties().local_mprops;
                let f = mp.principal_inertia_local_frame;
                let r = glamx::DMat3::from_quat(glamx::DQuat::from_xyzw(f.x as f64, f.y as f64, f.z as f64, f.w as f64));
                let p = mp.principal_inertia();
                let i = r * glamx::DMat3::from_diagonal(glamx::DVec3::new(p.x as f64, p.y as f64, p.z as f64)) * r.transpose();
                let com = mp.local_com;
                (mp.mass() as f64, [com.x as f64, com.y as f64, com.z as f64], i.transpose().to_cols_array())
            })
            .collect()
    }

    /// Per-dof damping and armature in MuJoCo's `qvel` order, as the multibody holds them.
    pub fn dof_damping_armature(&self) -> (Vec<f64>, Vec<f64>) {
        let mb = self.multibody();
        let (mut d, mut a) = (vec![0.0; self.nv()], vec![0.0; self.nv()]);
        for j in &self.joints {
            if j.kind != super::world::JointKind::Free {
                d[j.dof_address] = mb.damping()[j.rapier_dof] as f64;
                a[j.dof_address] = mb.armature()[j.rapier_dof] as f64;
            }
        }
        (d, a)
    }
}

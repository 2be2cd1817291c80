//! The simulated world: a model built as one Rapier multibody, with MuJoCo's state layout,
//! actuation and contact filtering.

use super::joint_chains::{root_chains, JointChain};
use super::limits::{limit_softness, JointLimit};
use crate::error::{Error, Result};
use crate::model::{GeomInfo, GeomType, JointType, Model};
use rapier3d::prelude::*;
use std::collections::{HashMap, HashSet};

/// Solver settings: where fidelity is traded against speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RapierSettings {
    /// Rapier substeps per MuJoCo timestep (default: 1).
    pub substeps: usize,
    /// Solver iterations per substep (default: 1: measured both faster and closer to MuJoCo's
    /// one-step dynamics than 2 or 4, whose stiffer contacts MuJoCo's soft ones do not have).
    pub solver_iterations: usize,
    /// Contact natural frequency (Hz) of dynamic-dynamic contacts (default: Rapier's).
    pub contact_frequency: Option<f32>,
    /// Contact natural frequency (Hz) of contacts with the ground (default: Rapier's).
    pub ground_contact_frequency: Option<f32>,
    /// Joint limits are soft, as MuJoCo's are: a limited joint with `solref_limit = (τ, ζ)` gets
    /// Rapier's limit softness with damping ratio ζ and natural frequency `scale / (2π τ ζ)` Hz
    /// (`scale` = 1 is the literal mapping of MuJoCo's spring; default 3: measured on the
    /// one-step test, it lowers the error of all six tasks, where 1 raises Ant's and Humanoid's
    /// and Rapier's rigid default raises Hopper's and Walker2d's). `None`: rigid limits.
    pub limit_frequency_scale: Option<f64>,
}

impl Default for RapierSettings {
    fn default() -> Self {
        Self {
            substeps: 1,
            solver_iterations: 1,
            contact_frequency: None,
            ground_contact_frequency: None,
            limit_frequency_scale: Some(3.0),
        }
    }
}

impl RapierSettings {
    /// The defaults for `model`: Rapier steps of at most 4 ms where the model has contacts, which
    /// keeps them within about a centimetre of the surface under random actions (3 substeps for
    /// HalfCheetah and Ant, 1 for the 2–3 ms tasks; at 2 the Ant sinks 1.3 cm); at most 5 ms
    /// without contacts, where substeps only buy integration accuracy (the pendulum: 2, one-step
    /// error 0.018 against 0.012 at 3 and 0.035 at 1).
    pub fn for_model(model: &Model) -> Self {
        let max_step = if model.has_contact_pairs() { 0.004 } else { 0.005 };
        Self { substeps: (model.companion.model.timestep / max_step - 1e-9).ceil().max(1.0) as usize, ..Self::default() }
    }
}

/// How a MuJoCo joint maps onto the multibody.
#[derive(Clone, Debug)]
pub(crate) struct JointMap {
    pub kind: JointKind,
    pub qpos_address: usize,
    pub dof_address: usize,
    /// Index of the joint's first degree of freedom in Rapier's generalized velocity.
    pub rapier_dof: usize,
    /// The Rapier joint coordinate holding a slide's or hinge's position (0–2 linear, 3–5
    /// angular), and the sign between it and MuJoCo's (−1 for a root-chain axis along minus a
    /// world axis).
    pub coord: usize,
    pub sign: f32,
    /// For a [`JointKind::RootAxis`] slide: the root link's position along `coord` at zero.
    pub origin: f32,
    /// Multibody link id of the joint's child link.
    pub link: usize,
    /// The child link's rigid body and its parent link's rigid body.
    pub child: RigidBodyHandle,
    pub parent: RigidBodyHandle,
    /// Joint axis in the child link frame.
    pub axis: Vector,
    pub qpos0: f64,
}

/// A MuJoCo joint type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum JointKind {
    Free,
    Slide,
    Hinge,
    /// A slide or hinge of a chain from the world, carried by the free root it becomes
    /// (`joint_chains.rs`): `coord` names the root's coordinate.
    RootAxis,
}

/// A free root that stands for a root chain (`joint_chains.rs`), derived once from its joints.
#[derive(Clone, Copy, Debug)]
struct ChainRoot {
    /// The root's first dof in Rapier's generalized velocity, and its link.
    first_dof: usize,
    link: usize,
    /// The root's coordinates the chain has (0–2 linear, 3–5 angular).
    free: [bool; 6],
    /// The chain's hinge coordinate, if it has one.
    hinge: Option<usize>,
}

impl ChainRoot {
    fn of(joints: &[JointMap]) -> Option<Self> {
        let axes: Vec<&JointMap> = joints.iter().filter(|j| j.kind == JointKind::RootAxis).collect();
        let first = axes.first()?;
        let mut free = [false; 6];
        for j in &axes {
            free[j.coord] = true;
        }
        Some(Self {
            first_dof: first.rapier_dof - first.coord,
            link: first.link,
            free,
            hinge: axes.iter().map(|j| j.coord).find(|c| *c >= 3),
        })
    }
}

/// A MuJoCo body's place in the world.
#[derive(Clone, Debug)]
pub(crate) struct BodyMap {
    pub handle: RigidBodyHandle,
    /// MuJoCo body frame origin in the link frame.
    pub origin: Vector,
    pub mass: f64,
    /// Index (into the body list) of the body's top-level ancestor below the world.
    pub root: usize,
}

/// Excludes MuJoCo's filtered pairs: a body and its parent body, unless the parent is the world.
struct ContactFilter {
    excluded: HashSet<(RigidBodyHandle, RigidBodyHandle)>,
}

impl PhysicsHooks for ContactFilter {
    fn filter_contact_pair(&self, ctx: &PairFilterContext) -> Option<SolverFlags> {
        match (ctx.rigid_body1, ctx.rigid_body2) {
            (Some(a), Some(b)) if a == b || self.excluded.contains(&(a, b)) || self.excluded.contains(&(b, a)) => None,
            _ => Some(SolverFlags::COMPUTE_RIGID_IMPULSES),
        }
    }
}

/// A model simulated on a Rapier multibody, with state in MuJoCo's order and conventions.
pub struct RapierWorld {
    model: Model,
    settings: RapierSettings,
    pw: PhysicsWorld,
    /// The world right after construction, restored by `set_state`.
    snapshot: Snapshot,
    hooks: ContactFilter,
    pub(crate) joints: Vec<JointMap>,
    pub(crate) bodies: Vec<BodyMap>,
    multibody: MultibodyIndex,
    ctrl: Vec<f64>,
    actuator_joint: Vec<usize>,
    limits: Vec<JointLimit>,
    nq: usize,
    nv: usize,
    stepped: bool,
    /// [`RapierWorld::root_slide_constraint_force`] of the last substep.
    pub(crate) slide_limit_force: f64,
    /// The free root's turn about a [`JointKind::RootAxis`] hinge, unwrapped (a quaternion only
    /// knows it modulo 2π; MuJoCo's hinge angle is unbounded).
    root_angle: f64,
    chain_root: Option<ChainRoot>,
}

fn v3(a: [f64; 3]) -> Vector {
    Vector::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

fn urdf_pose(p: &urdf_rs::Pose) -> Pose {
    Pose::from_parts(
        Vector::new(p.xyz[0] as f32, p.xyz[1] as f32, p.xyz[2] as f32),
        Rotation::from_euler(glamx::EulerRot::ZYX, p.rpy[2] as f32, p.rpy[1] as f32, p.rpy[0] as f32),
    )
}

fn groups(g: &GeomInfo) -> InteractionGroups {
    InteractionGroups::new(Group::from_bits_truncate(g.contype), Group::from_bits_truncate(g.conaffinity), InteractionTestMode::Or)
}

/// The parts of a Rapier world that a step changes, saved once after construction so that
/// `set_state` can restore a fresh world (no warm start, no contact cache) without rebuilding it.
#[derive(Clone)]
struct Snapshot {
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
}

impl Snapshot {
    fn of(pw: &PhysicsWorld) -> Self {
        Self {
            islands: pw.islands.clone(),
            broad_phase: pw.broad_phase.clone(),
            narrow_phase: pw.narrow_phase.clone(),
            bodies: pw.bodies.clone(),
            colliders: pw.colliders.clone(),
            impulse_joints: pw.impulse_joints.clone(),
            multibody_joints: pw.multibody_joints.clone(),
        }
    }

    fn restore(&self, pw: &mut PhysicsWorld) {
        pw.islands.clone_from(&self.islands);
        pw.broad_phase.clone_from(&self.broad_phase);
        pw.narrow_phase.clone_from(&self.narrow_phase);
        pw.bodies.clone_from(&self.bodies);
        pw.colliders.clone_from(&self.colliders);
        pw.impulse_joints.clone_from(&self.impulse_joints);
        pw.multibody_joints.clone_from(&self.multibody_joints);
        pw.physics_pipeline = PhysicsPipeline::new();
        pw.ccd_solver = CCDSolver::new();
    }
}

/// Link poses at the reference configuration, from the root down.
struct LinkPoses<'a> {
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
    pose: HashMap<String, Pose>,
}

impl<'a> LinkPoses<'a> {
    fn new(urdf: &'a urdf_rs::Robot) -> Self {
        Self { parent_joint: urdf.joints.iter().map(|j| (j.child.link.as_str(), j)).collect(), pose: HashMap::new() }
    }

    fn of(&mut self, name: &str) -> Pose {
        if let Some(p) = self.pose.get(name) {
            return *p;
        }
        let p = match self.parent_joint.get(name).copied() {
            Some(j) => self.of(&j.parent.link) * urdf_pose(&j.origin),
            None => Pose::IDENTITY,
        };
        self.pose.insert(name.to_string(), p);
        p
    }
}

/// The mass properties of a URDF inertial, with principal axes found in f64 (f32 eigenvectors of
/// near-degenerate inertias lose 1e-5).
fn mass_properties(i: &urdf_rs::Inertial) -> MassProperties {
    let t = &i.inertia;
    let m = rapier3d::na::Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let mut eig = m.symmetric_eigen();
    if eig.eigenvectors.determinant() < 0.0 {
        eig.eigenvectors.swap_columns(1, 2);
        eig.eigenvalues.swap_rows(1, 2);
    }
    let q = rapier3d::na::UnitQuaternion::from_matrix(&eig.eigenvectors);
    let frame = Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32);
    let principal = Vector::new(eig.eigenvalues[0] as f32, eig.eigenvalues[1] as f32, eig.eigenvalues[2] as f32);
    let com = Vector::new(i.origin.xyz[0] as f32, i.origin.xyz[1] as f32, i.origin.xyz[2] as f32);
    MassProperties::with_principal_inertia_frame(com, i.mass.value as f32, principal, frame)
}

/// Stage 1: an empty Rapier world with the model's gravity, timestep and the solver settings.
fn empty_world(model: &Model, settings: &RapierSettings) -> PhysicsWorld {
    let c = &model.companion;
    let mut pw = PhysicsWorld::new();
    pw.gravity = v3(c.model.gravity);
    let params = &mut pw.integration_parameters;
    params.dt = c.model.timestep as f32;
    params.num_solver_iterations = settings.solver_iterations.max(1);
    if let Some(f) = settings.contact_frequency {
        params.contact_softness.natural_frequency = f;
    }
    if let Some(f) = settings.ground_contact_frequency {
        params.static_contact_softness.natural_frequency = f;
    }
    // MuJoCo's contacts are critically damped (solref damping ratio 1); Rapier's default ζ = 10
    // lets hard impacts sink centimetres into the floor before they are pushed out.
    params.static_contact_softness.damping_ratio = 1.0;
    pw
}

/// Stage 2: one rigid body per link (the world link fixed, carrying the floor) with its
/// inertial and colliders; the massless links of root chains are left out.
fn insert_bodies(pw: &mut PhysicsWorld, model: &Model, chains: &[JointChain]) -> Result<HashMap<String, RigidBodyHandle>> {
    let c = &model.companion;
    let bad = |reason: String| Error::Model { what: c.model.name.clone(), reason };
    let geom_by_name: HashMap<&str, &GeomInfo> = c.geom.iter().map(|g| (g.name.as_str(), g)).collect();
    let left_out: HashSet<&str> = chains.iter().flat_map(|ch| ch.inner_links()).collect();
    let mut poses = LinkPoses::new(&model.urdf);
    let mut handle: HashMap<String, RigidBodyHandle> = HashMap::new();
    for link in model.urdf.links.iter().filter(|l| !left_out.contains(l.name.as_str())) {
        let is_world = link.name == "world";
        let mut rb = if is_world { RigidBodyBuilder::fixed() } else { RigidBodyBuilder::dynamic() }
            .pose(poses.of(&link.name))
            .linear_damping(0.0)
            .angular_damping(0.0)
            .can_sleep(false);
        let mass_props = (!is_world && link.inertial.mass.value > 0.0).then(|| mass_properties(&link.inertial));
        if let Some(mp) = mass_props {
            rb = rb.additional_mass_properties(mp);
        }
        let h = pw.insert_body(rb);
        handle.insert(link.name.clone(), h);
        for col in &link.collision {
            let name = col.name.as_deref().unwrap_or("");
            let g = geom_by_name.get(name).ok_or_else(|| bad(format!("collision `{name}` has no geom in the companion file")))?;
            let shape = match &col.geometry {
                urdf_rs::Geometry::Capsule { radius, length } => SharedShape::capsule_z(*length as f32 / 2.0, *radius as f32),
                urdf_rs::Geometry::Sphere { radius } => SharedShape::ball(*radius as f32),
                urdf_rs::Geometry::Box { size } => SharedShape::cuboid(size[0] as f32 / 2.0, size[1] as f32 / 2.0, size[2] as f32 / 2.0),
                other => return Err(bad(format!("collision `{name}` has unsupported geometry {other:?}"))),
            };
            let collider = ColliderBuilder::new(shape)
                .position(urdf_pose(&col.origin))
                .density(0.0)
                .friction(g.friction[0] as f32)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(groups(g))
                .active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS);
            pw.insert_collider(collider, Some(h));
        }
        if let Some(mp) = mass_props {
            // Colliders inserted after the body reset its mass properties: set them again.
            let body = &mut pw.bodies[h];
            body.set_additional_mass_properties(mp, false);
            body.recompute_mass_properties_from_colliders(&pw.colliders);
        }
        if is_world {
            for g in c.geom.iter().filter(|g| g.kind == GeomType::Plane) {
                let floor = ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z))
                    .friction(g.friction[0] as f32)
                    .friction_combine_rule(CoefficientCombineRule::Max)
                    .collision_groups(groups(g));
                pw.insert_collider(floor, Some(h));
            }
        }
    }
    Ok(handle)
}

/// Stage 3: the URDF joints as multibody joints, parents before children (URDF order is not
/// guaranteed to be), with soft limits. Floating joints and root chains insert nothing: their
/// child becomes the multibody's free root.
fn insert_joints(
    pw: &mut PhysicsWorld,
    model: &Model,
    settings: &RapierSettings,
    chains: &[JointChain],
    handle: &HashMap<String, RigidBodyHandle>,
) -> Result<()> {
    let c = &model.companion;
    let parent_joint: HashSet<&str> = model.urdf.joints.iter().map(|j| j.child.link.as_str()).collect();
    let mut inserted: HashSet<&str> = HashSet::new();
    let mut remaining: Vec<&urdf_rs::Joint> = model.urdf.joints.iter().collect();
    while !remaining.is_empty() {
        let before = remaining.len();
        remaining.retain(|j| {
            let parent_ready =
                j.parent.link == "world" || inserted.contains(j.parent.link.as_str()) || !parent_joint.contains(j.parent.link.as_str());
            if !parent_ready {
                return true;
            }
            inserted.insert(j.child.link.as_str());
            if matches!(j.joint_type, urdf_rs::JointType::Floating) || chains.iter().any(|ch| ch.joints.iter().any(|cj| cj.name == j.name))
            {
                return false;
            }
            let axis = Vector::new(j.axis.xyz[0] as f32, j.axis.xyz[1] as f32, j.axis.xyz[2] as f32).normalize_or_zero();
            let origin = urdf_pose(&j.origin);
            let (mask, lim_axis) = match j.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    (JointAxesMask::LOCKED_REVOLUTE_AXES, Some(JointAxis::AngX))
                }
                urdf_rs::JointType::Prismatic => (JointAxesMask::LOCKED_PRISMATIC_AXES, Some(JointAxis::LinX)),
                _ => (JointAxesMask::LOCKED_FIXED_AXES, None),
            };
            let basis = if axis == Vector::ZERO { Rotation::IDENTITY } else { GenericJoint::complete_ang_frame(axis) };
            let mut b = GenericJointBuilder::new(mask)
                .local_frame1(origin * Pose::from_rotation(basis))
                .local_frame2(Pose::from_rotation(basis))
                .contacts_enabled(false);
            if let (Some(ax), urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic) = (lim_axis, &j.joint_type) {
                if j.limit.lower > -1e29 || j.limit.upper < 1e29 {
                    b = b.limits(ax, [j.limit.lower as f32, j.limit.upper as f32]);
                    let solref = c.joint.iter().find(|ji| ji.name == j.name).map(|ji| ji.solref_limit.as_slice());
                    if let Some(softness) =
                        settings.limit_frequency_scale.zip(solref).and_then(|(scale, solref)| limit_softness(solref, scale))
                    {
                        b = b.softness(softness);
                    }
                }
            }
            pw.insert_multibody_joint(handle[&j.parent.link], handle[&j.child.link], b.build());
            false
        });
        if remaining.len() == before {
            return Err(Error::Model { what: c.model.name.clone(), reason: "the URDF joints do not form a tree".into() });
        }
    }
    Ok(())
}

/// Stage 4: where each MuJoCo joint lives in the multibody (its link, dof and coordinate).
fn joint_layout(
    pw: &mut PhysicsWorld,
    model: &Model,
    chains: &[JointChain],
    handle: &HashMap<String, RigidBodyHandle>,
) -> Result<(MultibodyIndex, Vec<JointMap>)> {
    let c = &model.companion;
    let bad = |reason: String| Error::Model { what: c.model.name.clone(), reason };
    let link_id = |pw: &PhysicsWorld, name: &str| pw.multibody_joints.rigid_body_link(handle[name]).map(|l| (l.multibody, l.id));
    let (multibody, _) = link_id(pw, &c.body[0].name).ok_or_else(|| bad("the first body is not part of a multibody".into()))?;
    {
        let mb = pw.multibody_joints.get_multibody_mut(multibody).expect("multibody exists");
        mb.set_self_contacts_enabled(true);
        mb.forward_kinematics(&pw.bodies, true);
    }
    let urdf = &model.urdf;
    let link_of_joint: HashMap<&str, &str> = urdf.joints.iter().map(|j| (j.name.as_str(), j.child.link.as_str())).collect();
    let parent_of_link: HashMap<&str, &str> = urdf.joints.iter().map(|j| (j.child.link.as_str(), j.parent.link.as_str())).collect();
    let mut joints = Vec::new();
    for j in &c.joint {
        let kind = match j.kind {
            JointType::Free => JointKind::Free,
            JointType::Slide => JointKind::Slide,
            JointType::Hinge => JointKind::Hinge,
            JointType::Ball => return Err(bad(format!("joint `{}`: the Rapier backend does not support ball joints", j.name))),
        };
        let chain: Option<&JointChain> = chains.iter().find(|ch| ch.joints.iter().any(|cj| cj.name == j.name));
        let child_link = match (kind, chain) {
            (JointKind::Free, _) => j.body.as_str(),
            (_, Some(ch)) => ch.child(),
            _ => link_of_joint[j.name.as_str()],
        };
        let (mbi, link) = link_id(pw, child_link).ok_or_else(|| bad(format!("joint `{}` is not in the multibody", j.name)))?;
        if mbi != multibody {
            return Err(bad(format!("joint `{}` is in a second multibody", j.name)));
        }
        let mb = pw.multibody_joints.get_multibody(multibody).expect("multibody exists");
        let kind = if chain.is_some() { JointKind::RootAxis } else { kind };
        let (coord, sign) = match (kind, chain) {
            (_, Some(ch)) => ch.coords[ch.joints.iter().position(|cj| cj.name == j.name).expect("in the chain")],
            (JointKind::Hinge, None) => (3, 1.0),
            _ => (0, 1.0),
        };
        // A free root's dofs are its six coordinates.
        let offset = if kind == JointKind::RootAxis { coord } else { 0 };
        let origin = match (kind, chain) {
            (JointKind::RootAxis, Some(ch)) if coord < 3 => ch.joints[0].origin.xyz[coord] as f32,
            _ => 0.0,
        };
        let rapier_dof = mb.link(link).expect("link exists").assembly_id() + offset;
        let parent_link = chain.map_or_else(|| parent_of_link.get(child_link).copied(), |ch| Some(ch.joints[0].parent.link.as_str()));
        let parent = parent_link.map(|p| handle[p]).unwrap_or(handle[child_link]);
        joints.push(JointMap {
            kind,
            qpos_address: j.qpos_address,
            dof_address: j.dof_address,
            rapier_dof,
            coord,
            sign,
            origin,
            link,
            child: handle[child_link],
            parent,
            axis: v3(j.axis),
            qpos0: j.qpos0[0],
        });
    }
    Ok((multibody, joints))
}

/// Stage 5: per-dof damping, armature, friction loss and springs (Rapier's default angular
/// damping zeroed first).
fn set_passive_terms(pw: &mut PhysicsWorld, model: &Model, multibody: MultibodyIndex, joints: &[JointMap]) -> Result<()> {
    let c = &model.companion;
    let mb = pw.multibody_joints.get_multibody_mut(multibody).expect("multibody exists");
    let n = mb.ndofs();
    if mb.damping().len() != n || mb.armature().len() != n || mb.frictions().len() != n {
        return Err(Error::Model { what: c.model.name.clone(), reason: format!("multibody per-dof arrays do not have its {n} dofs") });
    }
    mb.damping_mut().fill(0.0);
    mb.armature_mut().fill(0.0);
    mb.frictions_mut().fill(0.0);
    for (jm, ji) in joints.iter().zip(&c.joint) {
        if jm.kind == JointKind::Free {
            continue;
        }
        mb.damping_mut()[jm.rapier_dof] = ji.damping as f32;
        mb.armature_mut()[jm.rapier_dof] = ji.armature as f32;
        mb.frictions_mut()[jm.rapier_dof] = ji.frictionloss as f32;
        if ji.stiffness != 0.0 {
            let rest = (ji.springref[0] - ji.qpos0[0]) as f32 * jm.sign;
            mb.link_mut(jm.link).expect("link exists").joint.set_spring(jm.coord, ji.stiffness as f32, rest);
        }
    }
    Ok(())
}

/// Stage 6: MuJoCo's bodies on the Rapier bodies, and the contact exclusions of MuJoCo's parent
/// filter (a body never touches its parent body, unless the parent is the world).
fn body_maps(model: &Model, handle: &HashMap<String, RigidBodyHandle>) -> (Vec<BodyMap>, ContactFilter) {
    let c = &model.companion;
    let index_of: HashMap<&str, usize> = c.body.iter().enumerate().map(|(i, b)| (b.name.as_str(), i)).collect();
    let mut bodies = Vec::new();
    for b in &c.body {
        let mut root = index_of[b.name.as_str()];
        while c.body[root].parent != "world" {
            root = index_of[c.body[root].parent.as_str()];
        }
        bodies.push(BodyMap { handle: handle[&b.name], origin: v3(b.body_origin), mass: b.mass, root });
    }
    let excluded = c.body.iter().filter(|b| b.parent != "world").map(|b| (handle[&b.name], handle[&b.parent])).collect();
    (bodies, ContactFilter { excluded })
}

impl RapierWorld {
    /// Builds the world of `model` at its reference configuration (`qpos0`, zero velocity), in
    /// stages: the empty world, bodies and colliders, joints, the MuJoCo joint layout, passive
    /// terms, body maps and the contact filter.
    pub fn new(model: Model, settings: RapierSettings) -> Result<Self> {
        let c = &model.companion;
        let mut pw = empty_world(&model, &settings);
        let chains = root_chains(&model.urdf, c);
        let handle = insert_bodies(&mut pw, &model, &chains)?;
        insert_joints(&mut pw, &model, &settings, &chains, &handle)?;
        let (multibody, joints) = joint_layout(&mut pw, &model, &chains, &handle)?;
        set_passive_terms(&mut pw, &model, multibody, &joints)?;
        let (bodies, hooks) = body_maps(&model, &handle);
        let actuator_joint = c.actuator.iter().map(|a| c.joint.iter().position(|j| j.name == a.joint).expect("validated")).collect();
        let limits = c.joint.iter().filter_map(JointLimit::of).collect();
        let (nq, nv, nu) = (c.model.nq, c.model.nv, c.model.nu);
        let chain_root = ChainRoot::of(&joints);
        let qpos0: Vec<f64> = c.joint.iter().flat_map(|j| j.qpos0.clone()).collect();
        let snapshot = Snapshot::of(&pw);
        let mut world = Self {
            model,
            settings,
            pw,
            snapshot,
            hooks,
            joints,
            bodies,
            multibody,
            ctrl: vec![0.0; nu],
            actuator_joint,
            limits,
            nq,
            nv,
            stepped: false,
            slide_limit_force: 0.0,
            root_angle: 0.0,
            chain_root,
        };
        world.write_state(&qpos0, &vec![0.0; nv]);
        world.snapshot = Snapshot::of(&world.pw);
        Ok(world)
    }

    /// The world of `model` with [`RapierSettings::for_model`].
    pub fn for_model(model: Model) -> Result<Self> {
        let settings = RapierSettings::for_model(&model);
        Self::new(model, settings)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// Size of `qpos`.
    pub fn nq(&self) -> usize {
        self.nq
    }
    /// Size of `qvel`.
    pub fn nv(&self) -> usize {
        self.nv
    }
    /// Number of actuators.
    pub fn nu(&self) -> usize {
        self.ctrl.len()
    }
    /// Physics timestep (s).
    pub fn timestep(&self) -> f64 {
        self.model.companion.model.timestep
    }

    pub(crate) fn multibody(&self) -> &Multibody {
        self.pw.multibody_joints.get_multibody(self.multibody).expect("multibody exists")
    }

    pub(crate) fn bodies_set(&self) -> &RigidBodySet {
        &self.pw.bodies
    }

    /// `com − origin` of a body, in world axes.
    fn root_com_offset(&self, body: RigidBodyHandle) -> Vector {
        let rb = &self.pw.bodies[body];
        rb.center_of_mass() - rb.position().translation
    }

    pub(crate) fn narrow_phase(&self) -> &NarrowPhase {
        &self.pw.narrow_phase
    }

    /// Length of the last Rapier step (0 before any step).
    pub(crate) fn last_substep_dt(&self) -> f64 {
        if self.stepped {
            self.pw.integration_parameters.dt as f64
        } else {
            0.0
        }
    }

    pub(crate) fn colliders_set(&self) -> &ColliderSet {
        &self.pw.colliders
    }

    pub(crate) fn link_of(&self, body: RigidBodyHandle) -> usize {
        self.pw.multibody_joints.rigid_body_link(body).expect("every body is a multibody link").id
    }

    /// `qpos` in MuJoCo's order and conventions (free joint: position, quaternion w-x-y-z).
    pub fn qpos(&self) -> Vec<f64> {
        let mb = self.multibody();
        let mut q = vec![0.0; self.nq];
        for j in &self.joints {
            let joint = &mb.link(j.link).expect("link exists").joint;
            let c = joint.coords();
            match j.kind {
                JointKind::Free => {
                    let r = joint.joint_rot();
                    q[j.qpos_address..j.qpos_address + 7].copy_from_slice(&[
                        c[0] as f64,
                        c[1] as f64,
                        c[2] as f64,
                        r.w as f64,
                        r.x as f64,
                        r.y as f64,
                        r.z as f64,
                    ]);
                }
                JointKind::Slide | JointKind::Hinge => q[j.qpos_address] = (j.sign * c[j.coord]) as f64 + j.qpos0,
                JointKind::RootAxis if j.coord < 3 => q[j.qpos_address] = (j.sign * (c[j.coord] - j.origin)) as f64 + j.qpos0,
                JointKind::RootAxis => q[j.qpos_address] = j.sign as f64 * self.root_angle + j.qpos0,
            }
        }
        q
    }

    /// `qvel` in MuJoCo's order (free joint: linear velocity of the body origin in world axes,
    /// angular velocity in body axes).
    pub fn qvel(&self) -> Vec<f64> {
        let mb = self.multibody();
        let gv = mb.generalized_velocity();
        let mut v = vec![0.0; self.nv];
        for j in &self.joints {
            let d = j.rapier_dof;
            match j.kind {
                JointKind::Free => {
                    // Rapier's root velocity is its centre of mass's; MuJoCo's is the body origin's.
                    let rot = mb.link(j.link).expect("link exists").joint.joint_rot();
                    let w_world = Vector::new(gv[d + 3], gv[d + 4], gv[d + 5]);
                    let lin = Vector::new(gv[d], gv[d + 1], gv[d + 2]) - w_world.cross(self.root_com_offset(j.child));
                    let w = rot.inverse() * w_world;
                    v[j.dof_address..j.dof_address + 6].copy_from_slice(&[
                        lin.x as f64,
                        lin.y as f64,
                        lin.z as f64,
                        w.x as f64,
                        w.y as f64,
                        w.z as f64,
                    ]);
                }
                JointKind::RootAxis if j.coord < 3 => {
                    // The root's dofs are its centre of mass's velocity; the slides move its origin.
                    let d0 = d - j.coord;
                    let w = Vector::new(gv[d0 + 3], gv[d0 + 4], gv[d0 + 5]);
                    let lin = Vector::new(gv[d0], gv[d0 + 1], gv[d0 + 2]) - w.cross(self.root_com_offset(j.child));
                    v[j.dof_address] = (j.sign * lin[j.coord]) as f64;
                }
                _ => v[j.dof_address] = (j.sign * gv[d]) as f64,
            }
        }
        v
    }

    /// Whether every joint coordinate, the unwrapped planar pitch and every generalized velocity
    /// is finite (checked after every physics step, so it reads the multibody in place rather
    /// than building `qpos`/`qvel`).
    fn state_is_finite(&self) -> bool {
        let mb = self.multibody();
        self.root_angle.is_finite()
            && mb.generalized_velocity().iter().all(|v| v.is_finite())
            && self.joints.iter().all(|j| {
                let joint = &mb.link(j.link).expect("link exists").joint;
                let r = joint.joint_rot();
                joint.coords().iter().all(|c| c.is_finite()) && [r.x, r.y, r.z, r.w].iter().all(|c| c.is_finite())
            })
    }

    /// Sets the whole simulator state: positions, velocities, and a fresh solver (no warm start,
    /// no contact cache), so the next step depends on `(qpos, qvel, ctrl)` alone.
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<()> {
        check("qpos", qpos, self.nq)?;
        check("qvel", qvel, self.nv)?;
        self.snapshot.restore(&mut self.pw);
        self.stepped = false;
        self.slide_limit_force = 0.0;
        self.write_state(qpos, qvel);
        Ok(())
    }

    fn write_state(&mut self, qpos: &[f64], qvel: &[f64]) {
        let joints = self.joints.clone();
        let mb = self.pw.multibody_joints.get_multibody_mut(self.multibody).expect("multibody exists");
        let mut disp = vec![0.0f32; mb.ndofs()];
        for j in &joints {
            let joint = &mb.link(j.link).expect("link exists").joint;
            let c = joint.coords();
            let d = j.rapier_dof;
            match j.kind {
                JointKind::Free => {
                    let q = &qpos[j.qpos_address..j.qpos_address + 7];
                    for k in 0..3 {
                        disp[d + k] = q[k] as f32 - c[k];
                    }
                    let target = Rotation::from_xyzw(q[4] as f32, q[5] as f32, q[6] as f32, q[3] as f32).normalize();
                    let delta = (target * joint.joint_rot().inverse()).to_scaled_axis();
                    disp[d + 3..d + 6].copy_from_slice(&[delta.x, delta.y, delta.z]);
                }
                JointKind::Slide | JointKind::Hinge => disp[d] = j.sign * (qpos[j.qpos_address] - j.qpos0) as f32 - c[j.coord],
                JointKind::RootAxis if j.coord < 3 => disp[d] = j.origin + j.sign * (qpos[j.qpos_address] - j.qpos0) as f32 - c[j.coord],
                JointKind::RootAxis => {
                    let angle = j.sign as f64 * (qpos[j.qpos_address] - j.qpos0);
                    self.root_angle = angle;
                    let target = Rotation::from_axis_angle(Vector::ith(j.coord - 3, 1.0), angle as f32);
                    let delta = (target * joint.joint_rot().inverse()).to_scaled_axis();
                    let d0 = d - j.coord;
                    disp[d0 + 3..d0 + 6].copy_from_slice(&[delta.x, delta.y, delta.z]);
                }
            }
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&self.pw.bodies, false);
        mb.update_rigid_bodies(&mut self.pw.bodies, true);
        let com_offset =
            joints.iter().find(|j| matches!(j.kind, JointKind::Free | JointKind::RootAxis)).map(|j| self.root_com_offset(j.child));
        let mb = self.pw.multibody_joints.get_multibody_mut(self.multibody).expect("multibody exists");
        let rot_of_root = joints.iter().find(|j| j.kind == JointKind::Free).map(|j| mb.link(j.link).expect("link").joint.joint_rot());
        let mut gv = mb.generalized_velocity_mut();
        for j in &joints {
            let d = j.rapier_dof;
            match j.kind {
                JointKind::Free => {
                    let v = &qvel[j.dof_address..j.dof_address + 6];
                    let w = rot_of_root.expect("free joint") * Vector::new(v[3] as f32, v[4] as f32, v[5] as f32);
                    let lin = Vector::new(v[0] as f32, v[1] as f32, v[2] as f32) + w.cross(com_offset.expect("free joint"));
                    gv[d] = lin.x;
                    gv[d + 1] = lin.y;
                    gv[d + 2] = lin.z;
                    gv[d + 3] = w.x;
                    gv[d + 4] = w.y;
                    gv[d + 5] = w.z;
                }
                JointKind::RootAxis => {} // below, once the root's origin velocity and turn rate are known
                _ => gv[d] = j.sign * qvel[j.dof_address] as f32,
            }
        }
        // A root from a chain: the slides give its origin's velocity, the hinge its turn rate.
        if let Some(d0) = self.chain_root.map(|r| r.first_dof) {
            let (mut lin, mut w) = (Vector::ZERO, Vector::ZERO);
            for j in joints.iter().filter(|j| j.kind == JointKind::RootAxis) {
                let rate = j.sign * qvel[j.dof_address] as f32;
                if j.coord < 3 {
                    lin[j.coord] = rate
                } else {
                    w[j.coord - 3] = rate
                }
            }
            let lin = lin + w.cross(com_offset.expect("a root"));
            for k in 0..3 {
                gv[d0 + k] = lin[k];
                gv[d0 + 3 + k] = w[k];
            }
        }
    }

    /// Sets the controls (MuJoCo's `ctrl`, unclipped; the actuators clamp to their ranges).
    pub fn set_ctrl(&mut self, ctrl: &[f64]) -> Result<()> {
        check("ctrl", ctrl, self.ctrl.len())?;
        self.ctrl.copy_from_slice(ctrl);
        Ok(())
    }

    /// The generalized actuator force in `qvel` order (MuJoCo's `qfrc_actuator`).
    pub fn qfrc_actuator(&self) -> Vec<f64> {
        let mut f = vec![0.0; self.nv];
        for (a, (&j, &u)) in self.model.companion.actuator.iter().zip(self.actuator_joint.iter().zip(&self.ctrl)) {
            let u = if a.ctrllimited { u.clamp(a.ctrlrange[0], a.ctrlrange[1]) } else { u };
            f[self.joints[j].dof_address] += a.gear * u;
        }
        f
    }

    /// One physics step of `timestep`.
    pub fn step(&mut self) -> Result<()> {
        let actuation = self.qfrc_actuator();
        // An engaged limit holds back the actuator pushing into it, as MuJoCo's does (limits.rs).
        let mut forces = actuation.clone();
        if !self.limits.is_empty() {
            let q = self.qpos();
            for l in &self.limits {
                forces[l.dof_address] *= l.actuator_factor(q[l.qpos_address], forces[l.dof_address]);
            }
        }
        for rb in self.pw.bodies.iter_mut() {
            rb.1.reset_forces(false);
            rb.1.reset_torques(false);
        }
        // A joint torque as equal and opposite body torques (a force along a slide).
        for j in &self.joints {
            let tau = forces[j.dof_address] as f32;
            if tau == 0.0 || j.kind == JointKind::Free {
                continue;
            }
            let axis = *self.pw.bodies[j.child].rotation() * j.axis;
            let parent_dynamic = self.pw.bodies[j.parent].is_dynamic();
            match j.kind {
                JointKind::Hinge => {
                    self.pw.bodies[j.child].add_torque(axis * tau, false);
                    if parent_dynamic {
                        self.pw.bodies[j.parent].add_torque(-axis * tau, false);
                    }
                }
                _ => {
                    self.pw.bodies[j.child].add_force(axis * tau, false);
                    if parent_dynamic {
                        self.pw.bodies[j.parent].add_force(-axis * tau, false);
                    }
                }
            }
        }
        let substeps = self.settings.substeps.max(1);
        let dt = self.timestep() as f32 / substeps as f32;
        self.pw.integration_parameters.dt = dt;
        for s in 0..substeps {
            let last = s + 1 == substeps;
            let before = if last { self.root_slide_momentum() } else { None };
            self.pw.step_with_events(&self.hooks, &());
            self.hold_root_to_its_chain();
            if let Some(p) = before {
                self.slide_limit_force = self.root_slide_limit_force(p, dt as f64, actuation[self.joints[0].dof_address]);
            }
        }
        self.stepped = true;
        if !self.state_is_finite() {
            return Err(Error::Diverged(format!("{}: non-finite state after a step", self.model.companion.model.name)));
        }
        Ok(())
    }

    /// For a free root that stands for a chain from the world: zero its velocity along the
    /// coordinates the chain does not have (the planar roots' y, roll and yaw: nothing in those
    /// models pushes out of the plane, so this only removes round-off), and follow the hinge's
    /// unwrapped angle.
    fn hold_root_to_its_chain(&mut self) {
        let Some(root) = self.chain_root else { return };
        let mb = self.pw.multibody_joints.get_multibody_mut(self.multibody).expect("multibody exists");
        {
            let mut gv = mb.generalized_velocity_mut();
            for k in (0..6).filter(|k| !root.free[*k]) {
                gv[root.first_dof + k] = 0.0;
            }
        }
        if let Some(c) = root.hinge {
            let r = mb.link(root.link).expect("link exists").joint.joint_rot();
            let along = [r.x, r.y, r.z][c - 3];
            let wrapped = 2.0 * (along as f64).atan2(r.w as f64);
            let turn = (wrapped - self.root_angle).rem_euclid(std::f64::consts::TAU);
            self.root_angle += if turn > std::f64::consts::PI { turn - std::f64::consts::TAU } else { turn };
        }
    }

    /// One control step: `frame_skip` physics steps with the current controls.
    pub fn control_step(&mut self) -> Result<()> {
        for _ in 0..self.model.companion.model.frame_skip {
            self.step()?;
        }
        Ok(())
    }
}

fn check(what: &str, v: &[f64], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(Error::BadInput { what: what.into(), reason: format!("has {} entries, expected {n}", v.len()) });
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::BadInput { what: what.into(), reason: format!("entry {i} is {}, expected a finite number", v[i]) });
    }
    // The Rapier backend holds the state in f32.
    if let Some(i) = v.iter().position(|x| x.abs() > f32::MAX as f64) {
        return Err(Error::BadInput {
            what: what.into(),
            reason: format!("entry {i} is {:e}, beyond the Rapier backend's f32 range (magnitude at most {:e})", v[i], f32::MAX),
        });
    }
    Ok(())
}

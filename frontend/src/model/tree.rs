//! The kinematic tree: each joint's parent and child resolved (one parent per body, no
//! loops), the joints ordered from the ground outwards, and each joint lowered into
//! elementary frames (one per degree of freedom, fixed motions folded into the next
//! frame) with the springs and dampers of its coordinates. A joint on a beam starts with
//! a frame that follows the material point it is mounted at ([`Mount`]).

use super::bodies::Bodies;
use super::builder::{Builder, Scope};
use super::flex::Flex;
use super::joints::{Amount, JointSpec, Joints, MotionSpec};
use super::points::{abscissa, location};
use super::{
    Body, BodyId, Damper, Dof, DofKind, Frame, FrameId, Joint, Location, Mount, Spin, Spring,
};
use crate::diagnostics::{ModelError, closest, list};
use crate::geometry::{
    Mat3, Vec3, ident, is_identity, mat_mul, mat_vec, rotation, scale_axis, vec_add,
};
use crate::schema::{Fields, Name};
use crate::symbolic::{Expr, ExprArena};

/// What the joints add to a model.
pub(super) struct Tree {
    /// Elementary frames, parents first; 0 is the ground.
    pub(super) frames: Vec<Frame>,
    /// The joints, in tree order.
    pub(super) joints: Vec<Joint>,
    /// Springs on joint coordinates.
    pub(super) springs: Vec<Spring>,
    /// Dampers on joint coordinates.
    pub(super) dampers: Vec<Damper>,
}

/// The joints whose bodies could be found, as `(joint, parent, child)`.
struct Links {
    resolved: Vec<(usize, BodyId, BodyId)>,
    /// The joint that is each body's parent, if any.
    parent_of: Vec<Option<usize>>,
    /// Whether a joint could not be read or resolved (its child is then detached, which is
    /// reported once, there).
    unresolved: bool,
}

/// Resolves, orders and lowers the joints; sets each body's frame.
pub(super) fn build_tree(
    b: &mut Builder,
    top: &Fields<'_>,
    joints: &Joints,
    bodies: &mut Bodies,
    flex: &mut Flex,
) -> Tree {
    let ground = ground_frame(b);
    let mut tree = Tree {
        frames: vec![ground],
        joints: Vec::new(),
        springs: Vec::new(),
        dampers: Vec::new(),
    };
    let links = resolve_joints(b, joints, &bodies.list, flex);
    if joints.written == 0 && top.get("joints").is_some() {
        b.err(ModelError::new("the model has no joints: every body needs a joint to its parent (use kind `free` for a floating body)", top.get("joints").map(|y| y.span.clone()), "joints"));
    }
    let (order, placed) = order_from_ground(&links.resolved, bodies.list.len());
    report_unplaced(b, joints, bodies, &placed, &links);
    for &(ji, parent, child) in &order {
        lower_joint(
            b,
            &mut tree,
            &joints.specs[ji],
            parent,
            child,
            &mut bodies.list,
            flex,
        );
    }
    tree
}

/// The inertial frame `N`, the ground's.
fn ground_frame(b: &mut Builder) -> Frame {
    let ground_rot = ident(&mut b.arena);
    Frame {
        parent: 0,
        rot: ground_rot,
        trans: [b.arena.zero(); 3],
        dof: None,
        fixed_rot: ground_rot,
        fixed_trans: [b.arena.zero(); 3],
        body: Some(0),
        joint: None,
        mount: None,
        spin: None,
    }
}

/// The parent and child body of each joint, refusing a second parent, a self-joint, the
/// ground as a child and a joint hanging on a beam.
fn resolve_joints(b: &mut Builder, joints: &Joints, bodies: &[Body], flex: &Flex) -> Links {
    let specs = &joints.specs;
    let mut links = Links {
        resolved: Vec::new(),
        parent_of: vec![None; bodies.len()],
        unresolved: specs.len() < joints.written,
    };
    for (ji, j) in specs.iter().enumerate() {
        let parent = joint_body(b, bodies, j, &j.parent, "parent");
        let child = joint_body(b, bodies, j, &j.child, "child");
        let (Some(parent), Some(child)) = (parent, child) else {
            links.unresolved = true;
            continue;
        };
        if child == 0 {
            b.err(ModelError::new(
                "`ground` cannot be the child of a joint",
                Some(j.child.span.clone()),
                j.child.path.clone(),
            ));
            links.unresolved = true;
            continue;
        }
        if parent == child {
            b.err(ModelError::new(
                format!(
                    "joint `{}` joins body `{}` to itself",
                    j.name.text, bodies[child].name
                ),
                Some(j.child.span.clone()),
                j.child.path.clone(),
            ));
            links.unresolved = true;
            continue;
        }
        if let Some(first) = links.parent_of[child] {
            b.err(
                ModelError::new(format!("body `{}` has two parent joints (`{}` and `{}`)", bodies[child].name, specs[first].name.text, j.name.text), Some(j.child.span.clone()), j.child.path.clone())
                    .label("second parent")
                    .also(specs[first].child.span.clone(), "first parent")
                    .help("a model is a tree: every body has one parent; closed kinematic loops are not supported yet"),
            );
            continue;
        }
        if !flex.beams.iter().any(|bm| bm.body == parent) {
            for (key, written) in [("at", &j.mount.at), ("follow", &j.mount.follow_at)] {
                if let Some((y, path)) = written {
                    b.err(
                        ModelError::new(format!("`{key}` applies to a joint on a beam; the parent `{}` of joint `{}` is rigid", bodies[parent].name, j.name.text), Some(y.span.clone()), path.clone())
                            .label("not on a beam")
                            .help("on a rigid body the joint's place is its `origin` (a vector in the parent's frame)"),
                    );
                }
            }
        }
        links.parent_of[child] = Some(ji);
        links.resolved.push((ji, parent, child));
    }
    links
}

/// The body named `n` as the `role` (parent, child) of joint `j`.
fn joint_body(
    b: &mut Builder,
    bodies: &[Body],
    j: &JointSpec,
    n: &Name,
    role: &str,
) -> Option<BodyId> {
    if let Some(i) = bodies.iter().position(|x| x.name == n.text) {
        return Some(i);
    }
    let names: Vec<&str> = bodies.iter().map(|x| x.name.as_str()).collect();
    let e = ModelError::new(
        format!(
            "joint `{}` names an unknown {role} body `{}`",
            j.name.text, n.text
        ),
        Some(n.span.clone()),
        n.path.clone(),
    )
    .label("not defined under `bodies`");
    let e = match closest(&n.text, names.iter().copied()) {
        Some(c) => e.help(format!(
            "did you mean `{c}`? bodies in this model: {}",
            list(&names)
        )),
        None => e.help(format!("bodies in this model: {}", list(&names))),
    };
    b.r.unknown(e);
    None
}

/// The resolved joints from the ground outwards (each after its parent's), and which
/// bodies that reaches; bodies never reached are in a loop or detached.
fn order_from_ground(
    resolved: &[(usize, BodyId, BodyId)],
    n_bodies: usize,
) -> (Vec<(usize, BodyId, BodyId)>, Vec<bool>) {
    let mut placed = vec![false; n_bodies];
    placed[0] = true;
    let mut order = Vec::new();
    loop {
        let before = order.len();
        for &(ji, parent, child) in resolved {
            if placed[parent] && !placed[child] {
                placed[child] = true;
                order.push((ji, parent, child));
            }
        }
        if order.len() == before {
            break;
        }
    }
    (order, placed)
}

/// Reports each body the tree does not reach: without a parent joint, or in a loop.
fn report_unplaced(
    b: &mut Builder,
    joints: &Joints,
    bodies: &Bodies,
    placed: &[bool],
    links: &Links,
) {
    for (id, body) in bodies.list.iter().enumerate().skip(1) {
        if placed[id] || (links.unresolved && links.parent_of[id].is_none()) {
            continue;
        }
        match links.parent_of[id] {
            None => b.err(
                ModelError::new(
                    format!("body `{}` has no joint to a parent", body.name),
                    Some(bodies.spans[id].clone()),
                    format!("bodies[{}]", id - 1),
                )
                .label("not attached")
                .help("add a joint with this body as `child` (kind `free` for a floating body)"),
            ),
            // A body below one without a parent is not in a loop: that body is reported.
            Some(_) if !in_loop(id, links) => {}
            Some(ji) => {
                let child = &joints.specs[ji].child;
                b.err(
                    ModelError::new(format!("joints form a closed loop through body `{}`; closed kinematic loops are not supported yet", body.name), Some(child.span.clone()), child.path.clone()).label("part of a loop"),
                );
            }
        }
    }
}

/// Whether following the parent joints up from `body` comes back to it (rather than to a
/// body without a parent).
fn in_loop(body: BodyId, links: &Links) -> bool {
    let parent = |b: BodyId| {
        let ji = links.parent_of[b]?;
        links.resolved.iter().find(|r| r.0 == ji).map(|r| r.1)
    };
    let mut at = body;
    for _ in 0..links.parent_of.len() {
        match parent(at) {
            None => return false,
            Some(p) if p == body => return true,
            Some(p) => at = p,
        }
    }
    false
}

/// The frames of joint `j` from `parent`'s frame to `child`'s, with the springs and
/// dampers of its coordinates.
fn lower_joint(
    b: &mut Builder,
    tree: &mut Tree,
    j: &JointSpec,
    parent: BodyId,
    child: BodyId,
    bodies: &mut [Body],
    flex: &mut Flex,
) {
    let joint_index = tree.joints.len();
    tree.joints.push(Joint {
        name: j.name.text.clone(),
        parent,
        child,
    });
    let mut start = bodies[parent].frame;
    let mut undeformed = None;
    if let Some(beam) = flex.beams.iter().position(|bm| bm.body == parent) {
        match mount_frame(b, j, beam, start, joint_index, flex) {
            Mounting::Follow(frames) => {
                for mut frame in frames {
                    frame.parent = start;
                    tree.frames.push(frame);
                    start = tree.frames.len() - 1;
                }
            }
            Mounting::Undeformed(x) => undeformed = x.map(|x| (flex.beams[beam].axis, x)),
            Mounting::Refused => {}
        }
    }
    let mut chain = Chain::new(b, start, joint_index);
    if let Some((axis, x)) = undeformed {
        let mut e = [0.0; 3];
        e[axis] = 1.0;
        chain.translate(b, e, x);
    }
    for m in &j.motions {
        let Some((coord, amount)) = motion_amount(b, m, tree) else {
            continue;
        };
        // An axis of parameters: the motion along ±z between R and Rᵀ.
        if let Some(r) = &m.turned {
            chain.rotate_by(b, r);
        }
        match (m.kind, coord) {
            (DofKind::Translation, None) => chain.translate(b, m.axis, amount),
            (DofKind::Rotation, None) => chain.rotate(b, m.axis, amount),
            (DofKind::Translation, Some(ci)) => {
                chain.slide(b, &mut tree.frames, ci, m.axis, amount);
            }
            (DofKind::Rotation, Some(ci)) => chain.turn(b, &mut tree.frames, ci, m.axis, amount),
        }
        if let Some(r) = &m.turned {
            let rt = transpose(r);
            chain.rotate_by(b, &rt);
        }
    }
    if let Some(spec) = &j.spin
        && let Some((_, spin)) = b.spins.iter().find(|(n, _)| *n == j.name.text)
    {
        let spin = spin.clone();
        if let Some(f) = &spec.damper
            && let Some(c) = b.value(f, Scope::Params)
        {
            for &speed in &spin.speeds {
                tree.dampers.push(Damper { speed, c });
            }
        }
        chain.spin(b, &mut tree.frames, spin);
    }
    let frame = chain.finish(&mut tree.frames, start);
    tree.frames[frame].body = Some(child);
    bodies[child].frame = frame;
}

/// How a joint on a beam is mounted.
enum Mounting {
    /// On the material point: the frames that follow it (the point and the turn of the
    /// section in the first plane, then the turn in the second plane of a beam bending in
    /// two).
    Follow(Vec<Frame>),
    /// On the undeformed beam frame (`follow: false`), at the abscissa if one is given.
    Undeformed(Option<Expr>),
    /// The mounting was refused (reported); the joint goes on as on a rigid body.
    Refused,
}

/// The mounting of joint `j` on beam `beam` (whose body frame is `parent_frame`): with
/// `follow` (the default), the frame at the material point of abscissa `at`, turned with
/// its cross-section; without, the undeformed point `at` on the beam's axis.
fn mount_frame(
    b: &mut Builder,
    j: &JointSpec,
    beam: usize,
    parent_frame: FrameId,
    joint: usize,
    flex: &mut Flex,
) -> Mounting {
    let Some((y, path)) = &j.mount.at else {
        if !j.mount.follow {
            return Mounting::Undeformed(None);
        }
        b.err(
            ModelError::new(
                format!(
                    "joint `{}` hangs on the beam `{}` but does not say where: `at` (an abscissa along the beam) is required",
                    j.name.text, flex.beams[beam].name
                ),
                Some(j.parent.span.clone()),
                j.parent.path.clone(),
            )
            .label("a beam")
            .help("e.g. `at: L` for the tip; the child then follows the deflection and the slope there (`follow: false` mounts it on the undeformed beam frame)"),
        );
        return Mounting::Refused;
    };
    if !j.mount.follow {
        return match abscissa(b, flex, beam, y, path, "") {
            Some((x, _)) => Mounting::Undeformed(Some(x)),
            None => Mounting::Refused,
        };
    }
    let Some((rho, slopes, Location::Material { x, .. })) =
        location(b, flex, y, path, flex.beams[beam].body, &j.name.text)
    else {
        return Mounting::Refused;
    };
    let bm = &flex.beams[beam];
    let q: Vec<_> = b.coords.iter().map(|c| c.q).collect();
    let turns = bm.section_turns(&mut b.arena, &slopes, x, &q);
    let mut frames = Vec::new();
    // One frame per turn of the section; the first also moves to the material point.
    for (k, (normal, angle)) in turns.into_iter().enumerate() {
        let mut e = [0.0; 3];
        e[normal] = 1.0;
        let rot = rotation(&mut b.arena, e, angle);
        let zero = [b.arena.zero(); 3];
        let mut fixed_trans = zero;
        if k == 0 {
            fixed_trans[bm.axis] = x;
        }
        let fixed_rot = ident(&mut b.arena);
        frames.push(Frame {
            parent: parent_frame,
            rot,
            trans: if k == 0 { rho } else { zero },
            dof: None,
            fixed_rot,
            fixed_trans,
            body: None,
            joint: Some(joint),
            mount: Some(Mount {
                beam,
                x,
                normal,
                angle,
            }),
            spin: None,
        });
    }
    Mounting::Follow(frames)
}

/// The coordinate of a motion (`None` for a fixed one) and its amount: the coordinate,
/// the fixed value, or a locked coordinate's value. `None` for a coordinate that was
/// refused (reported already). Adds the coordinate's spring and damper.
fn motion_amount(
    b: &mut Builder,
    m: &MotionSpec,
    tree: &mut Tree,
) -> Option<(Option<usize>, Expr)> {
    match &m.amount {
        Amount::Fixed(e) => Some((None, *e)),
        Amount::Coord {
            name,
            spring,
            damper,
            rest,
        } => match b.coord_index.get(&name.text) {
            Some(&ci) => {
                let rest = match rest {
                    Some(f) => b.value(f, Scope::Params),
                    None => Some(b.arena.zero()),
                };
                if let Some(f) = spring
                    && let (Some(k), Some(rest)) = (b.value(f, Scope::Params), rest)
                {
                    tree.springs.push(Spring { coord: ci, k, rest });
                }
                if let Some(f) = damper
                    && let Some(c) = b.value(f, Scope::Params)
                {
                    tree.dampers.push(Damper {
                        speed: b.coords[ci].speed.unwrap_or(0),
                        c,
                    });
                }
                Some((Some(ci), b.arena.sym(b.coords[ci].q)))
            }
            None => b.locked.get(&name.text).map(|&e| (None, e)),
        },
    }
}

/// The rotation of a joint with body speeds: `Rx(a) Ry(b) Rz(c)` of three angles, or that
/// of a unit quaternion.
pub(crate) fn spin_rotation(a: &mut ExprArena, q: &[Expr], quaternion: bool) -> Mat3 {
    if quaternion {
        return quaternion_rotation(a, q);
    }
    let rx = rotation(a, [1.0, 0.0, 0.0], q[0]);
    let ry = rotation(a, [0.0, 1.0, 0.0], q[1]);
    let rz = rotation(a, [0.0, 0.0, 1.0], q[2]);
    let rxy = mat_mul(a, &rx, &ry);
    mat_mul(a, &rxy, &rz)
}

/// The rotation (child to parent) of the unit quaternion `(e0, e1, e2, e3)`:
/// `1 − 2(e2² + e3²)`, `2(e1 e2 − e0 e3)`, … (exact for a unit quaternion, which the
/// simulator keeps).
pub(crate) fn quaternion_rotation(a: &mut ExprArena, e: &[Expr]) -> Mat3 {
    let two = a.int(2);
    let one = a.one();
    let sq: Vec<Expr> = e.iter().map(|&x| a.pow(x, 2)).collect();
    let pr = |a: &mut ExprArena, i: usize, j: usize| a.mul(e[i], e[j]);
    let diag = |a: &mut ExprArena, i: usize, j: usize| {
        let s = a.add(sq[i], sq[j]);
        let t = a.mul(two, s);
        a.sub(one, t)
    };
    let off = |a: &mut ExprArena, (i, j): (usize, usize), (k, l): (usize, usize), plus: bool| {
        let x = pr(a, i, j);
        let y = pr(a, k, l);
        let s = if plus { a.add(x, y) } else { a.sub(x, y) };
        a.mul(two, s)
    };
    [
        [
            diag(a, 2, 3),
            off(a, (1, 2), (0, 3), false),
            off(a, (1, 3), (0, 2), true),
        ],
        [
            off(a, (1, 2), (0, 3), true),
            diag(a, 1, 3),
            off(a, (2, 3), (0, 1), false),
        ],
        [
            off(a, (1, 3), (0, 2), false),
            off(a, (2, 3), (0, 1), true),
            diag(a, 1, 2),
        ],
    ]
}

/// The transpose of a rotation: its inverse.
fn transpose(r: &Mat3) -> Mat3 {
    std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]))
}

/// The frames of one joint as they are made: fixed motions accumulate into a pending
/// offset and rotation, which the next degree of freedom's frame (or a last fixed
/// frame) takes.
struct Chain {
    /// The last frame made (at first the parent body's).
    current: FrameId,
    /// Pending offset, in `current`'s coordinates.
    trans: Vec3,
    /// Pending rotation.
    rot: Mat3,
    /// Whether a fixed motion is pending.
    pending: bool,
    joint: usize,
}

impl Chain {
    fn new(b: &mut Builder, start: FrameId, joint: usize) -> Chain {
        let trans = [b.arena.zero(); 3];
        Chain {
            current: start,
            trans,
            rot: ident(&mut b.arena),
            pending: false,
            joint,
        }
    }

    /// A fixed translation along `axis` by `amount` (in the pending rotated axes).
    fn translate(&mut self, b: &mut Builder, axis: [f64; 3], amount: Expr) {
        let v = scale_axis(&mut b.arena, axis, amount);
        let rv = mat_vec(&mut b.arena, &self.rot, &v);
        self.trans = vec_add(&mut b.arena, &self.trans, &rv);
        self.pending = true;
    }

    /// A fixed rotation about `axis` by `amount`.
    fn rotate(&mut self, b: &mut Builder, axis: [f64; 3], amount: Expr) {
        let r = rotation(&mut b.arena, axis, amount);
        self.rot = mat_mul(&mut b.arena, &self.rot, &r);
        self.pending = true;
    }

    /// A fixed rotation by the matrix `r` (of parameters).
    fn rotate_by(&mut self, b: &mut Builder, r: &Mat3) {
        self.rot = mat_mul(&mut b.arena, &self.rot, r);
        self.pending = true;
    }

    /// Adds `frame` after the current one and makes it current; nothing is pending then.
    fn push(&mut self, b: &mut Builder, frames: &mut Vec<Frame>, frame: Frame) {
        frames.push(frame);
        self.current = frames.len() - 1;
        self.trans = [b.arena.zero(); 3];
    }

    /// A translation DOF (coordinate `ci`) along `axis`.
    fn slide(
        &mut self,
        b: &mut Builder,
        frames: &mut Vec<Frame>,
        ci: usize,
        axis: [f64; 3],
        amount: Expr,
    ) {
        // The DOF axis must be constant in the DOF frame's parent, so a pending fixed
        // rotation gets a frame of its own first.
        if !is_identity(&b.arena, &self.rot) {
            let frame = self.fixed_frame();
            self.push(b, frames, frame);
        }
        let v = scale_axis(&mut b.arena, axis, amount);
        let trans = vec_add(&mut b.arena, &self.trans, &v);
        let rot = ident(&mut b.arena);
        let frame = Frame {
            parent: self.current,
            rot,
            trans,
            dof: Some(Dof {
                coord: ci,
                speed: b.coords[ci].speed.unwrap_or(0),
                kind: DofKind::Translation,
                axis,
            }),
            fixed_rot: rot,
            fixed_trans: self.trans,
            body: None,
            joint: Some(self.joint),
            mount: None,
            spin: None,
        };
        self.push(b, frames, frame);
        self.rot = ident(&mut b.arena);
        self.pending = false;
    }

    /// A rotation DOF (coordinate `ci`) about `axis`, after the pending rotation.
    fn turn(
        &mut self,
        b: &mut Builder,
        frames: &mut Vec<Frame>,
        ci: usize,
        axis: [f64; 3],
        amount: Expr,
    ) {
        let r = rotation(&mut b.arena, axis, amount);
        let rot = mat_mul(&mut b.arena, &self.rot, &r);
        let frame = Frame {
            parent: self.current,
            rot,
            trans: self.trans,
            dof: Some(Dof {
                coord: ci,
                speed: b.coords[ci].speed.unwrap_or(0),
                kind: DofKind::Rotation,
                axis,
            }),
            fixed_rot: self.rot,
            fixed_trans: self.trans,
            body: None,
            joint: Some(self.joint),
            mount: None,
            spin: None,
        };
        self.push(b, frames, frame);
        self.rot = ident(&mut b.arena);
        self.pending = false;
    }

    /// A rotation with body angular velocities as speeds, after the pending rotation:
    /// `R = Rx(a) Ry(b) Rz(c)` of three angles, or the rotation of a unit quaternion
    /// (`e0` its scalar part).
    fn spin(&mut self, b: &mut Builder, frames: &mut Vec<Frame>, spin: Spin) {
        let a = &mut b.arena;
        let q: Vec<Expr> = spin.coords.iter().map(|&c| a.sym(b.coords[c].q)).collect();
        let r = spin_rotation(a, &q, spin.quaternion);
        let rot = mat_mul(a, &self.rot, &r);
        // Body velocity speeds: the origin moves by (x, y, z) along the pending axes.
        let trans = match spin.lin {
            Some((lc, _)) => {
                let x = lc.map(|c| a.sym(b.coords[c].q));
                let d = mat_vec(a, &self.rot, &x);
                vec_add(a, &self.trans, &d)
            }
            None => self.trans,
        };
        let frame = Frame {
            rot,
            trans,
            spin: Some(spin),
            ..self.fixed_frame()
        };
        self.push(b, frames, frame);
        self.rot = ident(&mut b.arena);
        self.pending = false;
    }

    /// A frame of the pending fixed motions, after the current one.
    fn fixed_frame(&self) -> Frame {
        Frame {
            parent: self.current,
            rot: self.rot,
            trans: self.trans,
            dof: None,
            fixed_rot: self.rot,
            fixed_trans: self.trans,
            body: None,
            joint: Some(self.joint),
            mount: None,
            spin: None,
        }
    }

    /// The child body's frame: the last one made, or a fixed frame of what is pending
    /// (always one for a joint without motions, so that each body has its own frame).
    fn finish(self, frames: &mut Vec<Frame>, start: FrameId) -> FrameId {
        if self.pending || self.current == start {
            frames.push(self.fixed_frame());
            return frames.len() - 1;
        }
        self.current
    }
}

#[cfg(test)]
mod tests {
    use super::super::{DofKind, load_err, load_ok};

    const TWO_BODIES: &str = "parameters: {th0: 0.5}\nbodies:\n  - {name: a, mass: 1, inertia: [1, 1, 1]}\n  - {name: w, mass: 1, inertia: [1, 1, 1]}\njoints:\n";

    #[test]
    fn a_fixed_rotation_before_a_slide_gets_a_frame_of_its_own() {
        let m = load_ok(&format!(
            "{TWO_BODIES}  - {{name: r, kind: prismatic, parent: ground, child: a, rotation: [{{axis: z, angle: th0}}], axis: x, coordinate: s}}\n  - {{name: f, kind: fixed, parent: a, child: w, origin: [1, 0, 0]}}\n"
        ));
        // ground, the fixed rotation, the slide, the weld.
        assert_eq!(m.frames.len(), 4);
        assert!(m.frames[1].dof.is_none() && m.frames[1].body.is_none());
        let slide = &m.frames[2];
        assert_eq!(slide.parent, 1);
        assert_eq!(
            slide.dof.as_ref().map(|d| d.kind),
            Some(DofKind::Translation)
        );
        assert_eq!((m.bodies[1].frame, m.bodies[2].frame), (2, 3));
        let weld = &m.frames[3];
        assert_eq!(
            (weld.parent, weld.dof.is_none(), weld.joint),
            (2, true, Some(1))
        );
    }

    #[test]
    fn a_locked_coordinate_is_its_value() {
        let m = load_ok(&format!(
            "locked: {{c: 0.2}}\n{TWO_BODIES}  - {{name: g, kind: gimbal, parent: ground, child: a, coordinates: [a1, c, a3]}}\n  - {{name: f, kind: fixed, parent: a, child: w}}\n"
        ));
        let names: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["a1", "a3"]);
        let dofs = m.frames.iter().filter(|f| f.dof.is_some()).count();
        assert_eq!(dofs, 2);
    }

    #[test]
    fn a_subtree_without_a_parent_is_not_a_loop() {
        let src = TWO_BODIES.replace(
            "joints:\n",
            "  - {name: x, mass: 1, inertia: [1, 1, 1]}\njoints:\n  - {name: j1, kind: revolute, parent: ground, child: a, coordinate: q1}\n  - {name: j2, kind: revolute, parent: w, child: x, coordinate: q2}\n",
        );
        let err = load_err(&src);
        assert!(err.contains("body `w` has no joint to a parent"), "{err}");
        assert!(!err.contains("loop"), "a cascade: {err}");
    }

    #[test]
    fn a_joint_refused_leaves_its_child_without_a_second_error() {
        let err = load_err(&format!(
            "{TWO_BODIES}  - {{name: j1, kind: revolute, parent: a, child: a, coordinate: q1}}\n  - {{name: j2, kind: fixed, parent: a, child: w}}\n"
        ));
        assert!(err.contains("joint `j1` joins body `a` to itself"), "{err}");
        assert_eq!(err.lines().count(), 1, "a cascade: {err}");
    }

    #[test]
    fn a_refused_body_name_is_the_only_error() {
        // The body's name has a zero-width space: the body is refused, and the joint and
        // the point that name it (as `a`, the name the user sees) are no errors of their own.
        let err = load_err(
            "bodies:\n  - {name: \"a\u{200b}\", mass: 1, inertia: [1, 1, 1]}\njoints:\n  - {name: j1, kind: revolute, parent: ground, child: a, axis: z, coordinate: q1}\npoints:\n  - {name: tip, body: a, at: [1, 0, 0]}\n",
        );
        assert!(err.contains("invisible character U+200B"), "{err}");
        assert_eq!(err.lines().count(), 1, "a cascade: {err}");
    }

    #[test]
    fn a_body_has_one_parent_and_the_tree_no_loop() {
        let err = load_err(&format!(
            "{TWO_BODIES}  - {{name: j1, kind: revolute, parent: ground, child: a, coordinate: q1}}\n  - {{name: j2, kind: revolute, parent: ground, child: a, coordinate: q2}}\n  - {{name: j3, kind: fixed, parent: a, child: w}}\n"
        ));
        assert!(
            err.contains("body `a` has two parent joints (`j1` and `j2`)"),
            "{err}"
        );
        let err = load_err(&format!(
            "{TWO_BODIES}  - {{name: j1, kind: revolute, parent: w, child: a, coordinate: q1}}\n  - {{name: j2, kind: revolute, parent: a, child: w, coordinate: q2}}\n"
        ));
        assert!(
            err.contains("joints form a closed loop through body `a`"),
            "{err}"
        );
        let err = load_err(&format!(
            "{TWO_BODIES}  - {{name: j1, kind: revolute, parent: ground, child: a, coordinate: q1}}\n"
        ));
        assert!(err.contains("body `w` has no joint to a parent"), "{err}");
    }
}

//! One evaluation of `M(q)` and `f(t, q, q̇)`: the recursions of `kanegen_derive::kane`,
//! on numbers.
//!
//! Forward pass from the ground: angular velocity `ω`, bias angular acceleration `α` and
//! bias origin acceleration `a` (`q̈ = 0`) of every frame, each in its own coordinates,
//! with gravity as an upward acceleration of the ground. Elements (beam points, point
//! masses on beams, absorbers) join their frame's inertia at their current position `ρ`
//! and add the inertia forces of their motion relative to the frame, `2 ω × ρ̇ + ρ̈`;
//! their own coordinates get the rows `M_kl = Σ m ∂ρ/∂q_k · ∂ρ/∂q_l` and
//! `Σ m ∂ρ/∂q_k · a_ρ` (bias), and their couplings with the joints below them through the
//! wrench of a unit local acceleration carried down to the ground. Backward pass: inertia
//! wrenches (Newton-Euler) less the loads, projected on each joint axis (bias forces), and
//! composite inertias, whose unit-motion wrenches carried down the tree give the joint
//! block of `M` (Featherstone, 2008).

use kanegen_frontend::symbolic::Expr;

use super::bind::{Base, BeamGeom, Data, Direction, Element, FrameData, Kind};
use super::spatial::{Inertia, M3, Rot, V3, wrench_to_parent};
use crate::formulas::{Formulas, Values};

/// Buffers of one evaluation, sized at bind time.
pub struct Work {
    /// Rotation frame → parent.
    rot: Vec<Rot>,
    /// Origin offset from the parent's, parent coordinates.
    trans: Vec<V3>,
    /// Rotation frame → ground (only when a load needs it).
    abs_rot: Vec<M3>,
    /// Angular velocity in the ground frame, own coordinates.
    omega: Vec<V3>,
    /// Bias angular acceleration, own coordinates.
    alpha: Vec<V3>,
    /// Bias acceleration of the origin (gravity included), own coordinates.
    acc: Vec<V3>,
    /// Inertia of each frame, then composite inertia (backward pass).
    inertia: Vec<Inertia>,
    /// Bias wrench (moment about the origin, force) of each frame's subtree.
    wn: Vec<V3>,
    wf: Vec<V3>,
    /// Bias generalized forces.
    pub(super) bias: Vec<f64>,
    /// Per local coordinate of one element: `Σ m ∂ρ/∂q_k` and `Σ m ρ × ∂ρ/∂q_k`.
    cf: Vec<V3>,
    cn: Vec<V3>,
    /// Kinematics of one element point.
    point: PointScratch,
    /// Absolute kinematics, for the springs between points.
    kin: super::kinematics::Kin,
    /// Of a frame that follows a beam: its partial velocities `Rᵀ ∂ρ/∂u_k` (own
    /// coordinates; empty for the other frames).
    mount_lin: Vec<Vec<V3>>,
}

impl Work {
    /// Buffers for `data`.
    pub fn new(data: &Data) -> Work {
        let nf = data.frames.len();
        let z = vec![V3::ZERO; nf];
        let nl = data.max_local;
        let nm = data.max_modes;
        Work {
            rot: vec![Rot::Identity; nf],
            trans: z.clone(),
            abs_rot: vec![M3::IDENTITY; if data.need_abs { nf } else { 0 }],
            omega: z.clone(),
            alpha: z.clone(),
            acc: z.clone(),
            inertia: vec![Inertia::ZERO; nf],
            wn: z.clone(),
            wf: z,
            bias: vec![0.0; data.n_q],
            cf: vec![V3::ZERO; nl],
            cn: vec![V3::ZERO; nl],
            point: PointScratch::new(nl.max(nm), nm),
            kin: super::kinematics::Kin::new(data),
            mount_lin: (data.frames.iter())
                .map(|f| vec![V3::ZERO; f.mount.as_ref().map_or(0, |m| m.geom.n())])
                .collect(),
        }
    }
}

/// The kinematics of one element point: its partial velocities, and the modal state of
/// the beam it is on.
struct PointScratch {
    /// Partial velocities `∂ρ/∂q_k`.
    d: Vec<V3>,
    /// Modal coordinates and rates of one beam, `B u` and `B u̇`.
    u: Vec<f64>,
    ud: Vec<f64>,
    bu: Vec<f64>,
    bud: Vec<f64>,
}

/// The frame kinematics of the current state, shared by the element terms.
struct FrameState<'a> {
    omega: V3,
    alpha: V3,
    acc: V3,
    qd: &'a [f64],
}

/// `M` (row-major) and `f` at one state.
#[allow(
    clippy::too_many_arguments,
    reason = "the state and the outputs of one evaluation"
)]
pub fn evaluate(
    data: &Data,
    w: &mut Work,
    formulas: &Formulas,
    values: &mut Values,
    t: f64,
    q: &[f64],
    qd: &[f64],
    u: &[f64],
    m: &mut [f64],
    f: &mut [f64],
) {
    formulas.eval(t, q, qd, u, &[], values);
    forward_pass(data, w, q, qd);
    w.inertia.copy_from_slice(&data.rigid);
    w.wn.fill(V3::ZERO);
    w.wf.fill(V3::ZERO);
    w.bias.fill(0.0);
    m.fill(0.0);
    for el in &data.elements {
        element_terms(data, w, el, q, qd, m);
    }
    section_terms(data, w, qd, m);
    frame_wrenches(data, w, values, q);
    // The elements between bodies need the absolute kinematics: formed once for both.
    if !(data.point_springs.is_empty() && data.bushings.is_empty()) {
        super::kinematics::frames(data, &mut w.kin, q, Some(qd), None);
        spring_wrenches(data, w, q, qd);
        bushing_wrenches(data, w);
    }
    backward_pass(data, w);
    joint_block(data, w, m);
    active_forces(data, &w.bias, values, q, qd, f);
}

/// Forward pass from the ground: each frame's rotation and offset from its parent, and
/// its angular velocity, bias angular acceleration and bias origin acceleration (gravity
/// as an upward acceleration of the ground), in its own coordinates.
fn forward_pass(data: &Data, w: &mut Work, q: &[f64], qd: &[f64]) {
    w.omega[0] = V3::ZERO;
    w.alpha[0] = V3::ZERO;
    w.acc[0] = -data.gravity;
    for i in 1..data.frames.len() {
        let fr = &data.frames[i];
        let p = fr.parent;
        let (wp, ap, lp) = (w.omega[p], w.alpha[p], w.acc[p]);
        if let Some(mt) = &fr.mount {
            mounted_frame(w, i, mt, (wp, ap, lp), q, qd);
            continue;
        }
        let (rot, d) = joint_transform(fr, q);
        w.rot[i] = rot;
        w.trans[i] = d;
        let mut at = if fr.at_origin {
            lp
        } else {
            lp + ap.cross(d) + wp.cross(wp.cross(d))
        };
        let mut om = rot.tr_mul_vec(wp);
        let mut al = rot.tr_mul_vec(ap);
        let mut own = V3::ZERO;
        if let Some(sp) = &fr.spin {
            let rate = sp.rate(qd);
            // Body velocity speeds: 2 (Rᵀ ω_p) × v + ω_rel × v in the frame.
            if sp.lin.is_some() {
                let v = sp.velocity(qd);
                own = 2.0 * om.cross(v) + rate.cross(v);
            }
            al += om.cross(rate);
            om += rate;
        }
        if let Some(dof) = fr.dof {
            let rate = qd[dof.coord] * dof.axis;
            if dof.rotation {
                al += om.cross(rate);
                om += rate;
            } else {
                at += 2.0 * wp.cross(rate);
            }
        }
        w.omega[i] = om;
        w.alpha[i] = al;
        w.acc[i] = rot.tr_mul_vec(at) + own;
    }
    if data.need_abs {
        w.abs_rot[0] = M3::IDENTITY;
        for i in 1..data.frames.len() {
            w.abs_rot[i] = w.rot[i].left_mul(&w.abs_rot[data.frames[i].parent]);
        }
    }
}

/// The forward step of frame `i`, which follows the material point `mt` of a beam: the
/// point's position `ρ`, velocity and bias acceleration in the parent (the beam's frame)
/// and the turn of its section, `θ = Σ φ_k' u_k` about `e_normal`.
#[inline(never)]
fn mounted_frame(
    w: &mut Work,
    i: usize,
    mt: &super::bind::MountData,
    (wp, ap, lp): (V3, V3, V3),
    q: &[f64],
    qd: &[f64],
) {
    let pt = &mut w.point;
    pt.gather(&mt.geom, q, qd);
    let n = mt.geom.n();
    let (rho, rdd) = if mt.translate {
        let (_, rho, rdd) = pt.beam_point(&mt.geom, &mt.feat);
        (rho, rdd)
    } else {
        // The second turn of a beam bending in two planes: no motion of the origin.
        pt.d[..n].fill(V3::ZERO);
        (V3::ZERO, V3::ZERO)
    };
    let (mut th, mut thd, mut rd) = (0.0, 0.0, V3::ZERO);
    for k in 0..n {
        th += mt.slope[k] * pt.u[k];
        thd += mt.slope[k] * pt.ud[k];
        rd += pt.ud[k] * pt.d[k];
    }
    let (s, c) = th.sin_cos();
    let rot = Rot::axis(mt.normal, c, s);
    for k in 0..n {
        w.mount_lin[i][k] = rot.tr_mul_vec(pt.d[k]);
    }
    let at = lp + ap.cross(rho) + wp.cross(wp.cross(rho)) + 2.0 * wp.cross(rd) + rdd;
    let mut om = rot.tr_mul_vec(wp);
    let mut rate = V3::ZERO;
    rate[mt.normal] = thd;
    w.alpha[i] = rot.tr_mul_vec(ap) + om.cross(rate);
    om += rate;
    w.omega[i] = om;
    w.acc[i] = rot.tr_mul_vec(at);
    w.rot[i] = rot;
    w.trans[i] = rho;
}

/// Calls `f(coordinate, value)` with the component of the wrench `(wn, wf)` (own
/// coordinates, about the origin) on each partial twist of frame `fr` (index `i`): its
/// DOF's axis, or for a frame that follows a beam `(φ_k' e_normal, Rᵀ ∂ρ/∂u_k)`.
#[inline]
fn project(fr: &FrameData, lin: &[V3], wn: V3, wf: V3, mut f: impl FnMut(usize, f64)) {
    if let Some(sp) = &fr.spin {
        for k in 0..3 {
            f(sp.speeds[k], wn[k]);
        }
        if let Some((_, ls)) = sp.lin {
            for k in 0..3 {
                f(ls[k], wf[k]);
            }
        }
    }
    if let Some(dof) = fr.dof {
        f(dof.coord, dof.axis.dot(if dof.rotation { wn } else { wf }));
    }
    project_mount(fr, lin, wn, wf, f);
}

/// The mount part of [`project`].
#[inline]
fn project_mount(fr: &FrameData, lin: &[V3], wn: V3, wf: V3, mut f: impl FnMut(usize, f64)) {
    if let Some(mt) = &fr.mount {
        for (k, &c) in mt.geom.coords.iter().enumerate() {
            f(c, mt.slope[k] * wn[mt.normal] + lin[k].dot(wf));
        }
    }
}

/// The rotation of a frame relative to its parent and the offset of its origin, at `q`.
#[inline]
fn joint_transform(fr: &FrameData, q: &[f64]) -> (Rot, V3) {
    if let Some(sp) = &fr.spin {
        let r = sp.rotation(q);
        let r = if fr.fixed_rot_identity {
            r
        } else {
            fr.fixed_rot.mul_mat(&r)
        };
        return (Rot::General(r), sp.offset(&fr.fixed_rot, fr.fixed_trans, q));
    }
    match fr.dof {
        Some(dof) if dof.rotation => {
            let r = match (fr.fixed_rot_identity, dof.unit) {
                (true, Some(k)) => {
                    let (s, c) = q[dof.coord].sin_cos();
                    Rot::axis(k, c, s)
                }
                (true, None) => Rot::General(M3::rotation(dof.axis, None, q[dof.coord])),
                (false, _) => {
                    let r = M3::rotation(dof.axis, dof.unit, q[dof.coord]);
                    Rot::General(fr.fixed_rot.mul_mat(&r))
                }
            };
            (r, fr.fixed_trans)
        }
        Some(dof) => (fr.base_rot, fr.fixed_trans + q[dof.coord] * dof.axis),
        None => (fr.base_rot, fr.fixed_trans),
    }
}

/// One element's terms: its points join the frame's inertia at their current position,
/// the inertia forces of their motion relative to the frame join the frame's bias
/// wrench, its own coordinates get their rows of `M` and bias, and its couplings with
/// the joints below it are added to `M`.
fn element_terms(data: &Data, w: &mut Work, el: &Element, q: &[f64], qd: &[f64], m: &mut [f64]) {
    let fi = el.frame;
    let nl = el.local.len();
    let fs = FrameState {
        omega: w.omega[fi],
        alpha: w.alpha[fi],
        acc: w.acc[fi],
        qd,
    };
    w.cf[..nl].fill(V3::ZERO);
    w.cn[..nl].fill(V3::ZERO);
    let mut acc = Acc {
        inertia: &mut w.inertia[fi],
        ext_n: V3::ZERO,
        ext_f: V3::ZERO,
        bias: &mut w.bias,
        m: &mut *m,
        n: data.n_q,
        cf: &mut w.cf[..nl],
        cn: &mut w.cn[..nl],
    };
    let pt = &mut w.point;
    match &el.kind {
        Kind::Points {
            geom,
            weights,
            feats,
        } => {
            pt.gather(geom, q, qd);
            for (k, &wt) in weights.iter().enumerate() {
                let feat = &feats[k * geom.stride..(k + 1) * geom.stride];
                let (s, rho, rdd) = pt.beam_point(geom, feat);
                acc.point(&fs, wt, s, rho, rdd, &pt.d[..nl], &el.local);
            }
        }
        Kind::Slider {
            mass,
            base,
            offset,
            dir,
            coord,
        } => {
            let (rho, rdd) = pt.slider(base, *offset, dir, *coord, q, qd);
            acc.point(&fs, *mass, 1.0, rho, rdd, &pt.d[..nl], &el.local);
        }
    }
    let (ext_n, ext_f) = (acc.ext_n, acc.ext_f);
    w.wn[fi] += ext_n;
    w.wf[fi] += ext_f;
    element_couplings(data, w, el, m);
}

/// The couplings of an element's coordinates with the joints below it: the wrench of a
/// unit local acceleration (`w.cn`, `w.cf`), carried down to the ground and projected on
/// every joint axis on the way.
fn element_couplings(data: &Data, w: &Work, el: &Element, m: &mut [f64]) {
    let n = data.n_q;
    for (j, &k) in el.local.iter().enumerate() {
        let (mut cn, mut cf) = (w.cn[j], w.cf[j]);
        let mut fr = el.frame;
        loop {
            let frame = &data.frames[fr];
            project(frame, &w.mount_lin[fr], cn, cf, |c, x| {
                m[c * n + k] += x;
                m[k * n + c] += x;
            });
            if fr == 0 || frame.parent == 0 {
                break;
            }
            (cn, cf) = wrench_to_parent(&w.rot[fr], w.trans[fr], frame.at_origin, cn, cf);
            fr = frame.parent;
        }
    }
}

/// The rotary inertia of beams' cross-sections beyond their frames': the modes' mass
/// matrix entries and bias `j (∫φ_r') α·n`, the frames' gyroscopic moment
/// `j (Σ ∫φ_r' u̇_r) ω × n`, and the moment `j (∫φ_r') n` of a unit modal acceleration
/// carried down to every joint below (`kanegen_derive::kane`'s `section_rotations`).
#[inline(never)]
fn section_terms(data: &Data, w: &mut Work, qd: &[f64], m: &mut [f64]) {
    let n = data.n_q;
    for sd in &data.sections {
        for &(r, s, x) in &sd.mass {
            m[r * n + s] += x;
        }
        let (om, al) = (w.omega[sd.frame], w.alpha[sd.frame]);
        for &(c, jt, nv) in &sd.modes {
            w.bias[c] += jt * al.dot(nv);
            w.wn[sd.frame] += (jt * qd[c]) * om.cross(nv);
            let (mut cn, mut cf) = (jt * nv, V3::ZERO);
            let mut fr = sd.frame;
            loop {
                let frame = &data.frames[fr];
                project(frame, &w.mount_lin[fr], cn, cf, |k, x| {
                    m[k * n + c] += x;
                    m[c * n + k] += x;
                });
                if fr == 0 || frame.parent == 0 {
                    break;
                }
                (cn, cf) = wrench_to_parent(&w.rot[fr], w.trans[fr], frame.at_origin, cn, cf);
                fr = frame.parent;
            }
        }
    }
}

/// The inertia wrench of every massive frame (about its origin) at the bias
/// accelerations, less the applied loads.
fn frame_wrenches(data: &Data, w: &mut Work, values: &Values, q: &[f64]) {
    for i in 1..data.frames.len() {
        if !data.massive[i] {
            continue;
        }
        let ine = &w.inertia[i];
        let (om, al, a) = (w.omega[i], w.alpha[i], w.acc[i]);
        w.wf[i] += ine.m * a + al.cross(ine.h) + om.cross(om.cross(ine.h));
        w.wn[i] += ine.i.mul_vec(al) + om.cross(ine.i.mul_vec(om)) + ine.h.cross(a);
    }
    for ld in &data.loads {
        let get = |h: &[Expr; 3]| V3([values.get(h[0]), values.get(h[1]), values.get(h[2])]);
        let (mut force, mut torque) = (get(&ld.force), get(&ld.torque));
        if let Some(c) = ld.components_in {
            let (rb, rl) = (&w.abs_rot[ld.frame], &w.abs_rot[c]);
            force = rb.tr_mul_vec(rl.mul_vec(force));
            torque = rb.tr_mul_vec(rl.mul_vec(torque));
        }
        let Some(bl) = &ld.beam else {
            w.wf[ld.frame] -= force;
            w.wn[ld.frame] -= torque + ld.at.cross(force);
            continue;
        };
        // The material point where it is now; its motion relative to the frame takes the
        // force (∂ρ/∂u_k) and the turning of the cross-section the torque (φ_k' n).
        w.point.gather(&bl.geom, q, q);
        // The section's turns at the point (angle, axis in the beam's frame before it).
        let mut r = M3::IDENTITY;
        let mut axes = [V3::ZERO; 3];
        for (p, (normal, coefs)) in bl.turns.iter().enumerate() {
            let theta: f64 = coefs.iter().map(|&(c, s)| s * q[c]).sum();
            let mut e = V3::ZERO;
            e[*normal] = 1.0;
            axes[p] = r.mul_vec(e);
            r = r.mul_mat(&M3::rotation(e, Some(*normal), theta));
        }
        if bl.section {
            force = r.mul_vec(force);
            torque = r.mul_vec(torque);
        }
        let (_, rho, _) = w.point.beam_point(&bl.geom, &bl.feat);
        w.wf[ld.frame] -= force;
        w.wn[ld.frame] -= torque + rho.cross(force);
        for (k, &c) in bl.geom.coords.iter().enumerate() {
            w.bias[c] -= w.point.d[k].dot(force);
        }
        for (p, (_, coefs)) in bl.turns.iter().enumerate() {
            let tp = axes[p].dot(torque);
            for &(c, s) in coefs {
                w.bias[c] -= s * tp;
            }
        }
    }
}

/// The springs between points as loads on their ends' frames: the tension pulls end 1
/// towards end 2 and end 2 towards end 1; an end on a beam also takes its share through the
/// deflection's partial velocities (after the absolute kinematics at `q`, `qd`).
fn spring_wrenches(data: &Data, w: &mut Work, q: &[f64], qd: &[f64]) {
    let states = super::kinematics::point_springs(data, &mut w.kin, q, qd);
    for (s, st) in data.point_springs.iter().zip(states) {
        for (e, end) in s.ends.iter().enumerate() {
            let sign = if e == 0 { 1.0 } else { -1.0 };
            let force = st.rot[e].tr_mul_vec((sign * st.tension) * st.dir);
            w.wf[end.frame] -= force;
            w.wn[end.frame] -= st.rho[e].cross(force);
            if let super::bind::PointAt::Beam { geom, feat } = &end.at {
                w.point.gather(geom, q, qd);
                let _ = w.point.beam_point(geom, feat);
                for (k, &c) in geom.coords.iter().enumerate() {
                    w.bias[c] -= w.point.d[k].dot(force);
                }
            }
        }
    }
}

/// The bushings as loads on their frames: `f = −(K δ + C δ̇)` and the moment
/// `m = E⁻ᵀ τ`, `τ = −(K θ + C θ̇)` (first frame's axes, from the power `τ · θ̇ = m · ω_rel`),
/// act on the second frame at its end point and, opposite, on the first frame at the same
/// point (after the absolute kinematics at `q`, `qd`).
#[inline(never)]
fn bushing_wrenches(data: &Data, w: &mut Work) {
    for b in &data.bushings {
        let st = super::kinematics::bushing_state(b, &w.kin, true);
        let g = |i: usize| -(b.k[i] * st.y[i] + b.c[i] * st.yd[i]);
        let f = V3([g(0), g(1), g(2)]);
        let tau = V3([g(3), g(4), g(5)]);
        // m = E⁻ᵀ τ: solve Eᵀ m = τ.
        let mut et = st.e;
        for i in 0..3 {
            for j in 0..3 {
                et.0[i][j] = st.e.0[j][i];
            }
        }
        let m = super::kinematics::solve3(&et, tau);
        // On the second frame (its own axes), at its end point.
        let ((f1, _), (f2, a2)) = (b.ends[0], b.ends[1]);
        let r2 = w.kin.rotation(f2);
        let (fw, mw) = (st.rot1.mul_vec(f), st.rot1.mul_vec(m));
        let (f_b, m_b) = (r2.tr_mul_vec(fw), r2.tr_mul_vec(mw));
        w.wf[f2] -= f_b;
        w.wn[f2] -= m_b + a2.cross(f_b);
        // On the first frame, opposite, at the same point (`st.r` in its axes).
        w.wf[f1] += f;
        w.wn[f1] += m + st.r.cross(f);
    }
}

/// Backward pass: the bias force of each joint (its subtree's wrench on its axis), and
/// the composite inertias.
fn backward_pass(data: &Data, w: &mut Work) {
    for i in (1..data.frames.len()).rev() {
        let fr = &data.frames[i];
        if let Some(dof) = fr.dof {
            w.bias[dof.coord] += dof.axis.dot(if dof.rotation { w.wn[i] } else { w.wf[i] });
        }
        if let Some(sp) = &fr.spin {
            for k in 0..3 {
                w.bias[sp.speeds[k]] += w.wn[i][k];
            }
            if let Some((_, ls)) = sp.lin {
                for (k, &s) in ls.iter().enumerate() {
                    w.bias[s] += w.wf[i][k];
                }
            }
        }
        if fr.mount.is_some() {
            let bias = &mut w.bias;
            project_mount(fr, &w.mount_lin[i], w.wn[i], w.wf[i], |c, x| bias[c] += x);
        }
        let p = fr.parent;
        if p != 0 {
            let (dn, df) = wrench_to_parent(&w.rot[i], w.trans[i], fr.at_origin, w.wn[i], w.wf[i]);
            w.wn[p] += dn;
            w.wf[p] += df;
            let moved = w.inertia[i].to_parent(&w.rot[i], w.trans[i], fr.at_origin);
            w.inertia[p].add(&moved);
        }
    }
}

/// The joint block of `M`: each joint's unit-motion wrench of its composite inertia,
/// carried down the tree and projected on every joint below.
fn joint_block(data: &Data, w: &Work, m: &mut [f64]) {
    if !data.mounted {
        return rigid_joint_block(data, w, m);
    }
    let n = data.n_q;
    for i in 1..data.frames.len() {
        let fr = &data.frames[i];
        let ine = &w.inertia[i];
        if let Some(sp) = &fr.spin {
            // The unit twists of the composite: angular e_k, (I e_k, e_k × h); linear
            // e_k, (h × e_k, m e_k); each projected on the frame's own twists.
            let lin = sp.lin.map(|(_, s)| s);
            for (k, rotation) in (0..3).map(|k| (k, true)).chain((0..3).map(|k| (k, false))) {
                let mut e = V3::ZERO;
                e[k] = 1.0;
                let (ci, wn, wf) = match (rotation, lin) {
                    (true, _) => (sp.speeds[k], ine.i.mul_vec(e), e.cross(ine.h)),
                    (false, Some(ls)) => (ls[k], ine.h.cross(e), ine.m * e),
                    (false, None) => continue,
                };
                for l in 0..3 {
                    m[sp.speeds[l] * n + ci] += wn[l];
                    if let Some(ls) = lin {
                        m[ls[l] * n + ci] += wf[l];
                    }
                }
                carry_column(data, w, m, i, ci, wn, wf);
            }
        }
        if let Some(dof) = fr.dof {
            let ci = dof.coord;
            let (wn, wf) = if dof.rotation {
                (ine.i.mul_vec(dof.axis), dof.axis.cross(ine.h))
            } else {
                (ine.h.cross(dof.axis), ine.m * dof.axis)
            };
            m[ci * n + ci] += dof.axis.dot(if dof.rotation { wn } else { wf });
            carry_column(data, w, m, i, ci, wn, wf);
        }
        if let Some(mt) = &fr.mount {
            // The wrench of the unit twist (ω, v) of the composite: (I ω + h × v,
            // m v + ω × h), projected on the frame's own twists and carried down.
            for (k, &ci) in mt.geom.coords.iter().enumerate() {
                let mut ang = V3::ZERO;
                ang[mt.normal] = mt.slope[k];
                let lin = w.mount_lin[i][k];
                let wn = ine.i.mul_vec(ang) + ine.h.cross(lin);
                let wf = ine.m * lin + ang.cross(ine.h);
                project(fr, &w.mount_lin[i], wn, wf, |c, x| m[c * n + ci] += x);
                carry_column(data, w, m, i, ci, wn, wf);
            }
        }
    }
}

/// [`joint_block`] of a model without frames mounted on beams: every frame has at most
/// one DOF and nothing else (kept apart: the general loop is slower for them).
fn rigid_joint_block(data: &Data, w: &Work, m: &mut [f64]) {
    let n = data.n_q;
    for i in 1..data.frames.len() {
        let Some(dof) = data.frames[i].dof else {
            continue;
        };
        let ci = dof.coord;
        let ine = &w.inertia[i];
        let (mut wn, mut wf) = if dof.rotation {
            (ine.i.mul_vec(dof.axis), dof.axis.cross(ine.h))
        } else {
            (ine.h.cross(dof.axis), ine.m * dof.axis)
        };
        m[ci * n + ci] += dof.axis.dot(if dof.rotation { wn } else { wf });
        let mut k = i;
        while data.frames[k].parent != 0 {
            (wn, wf) = wrench_to_parent(&w.rot[k], w.trans[k], data.frames[k].at_origin, wn, wf);
            k = data.frames[k].parent;
            if let Some(dk) = data.frames[k].dof {
                let x = dk.axis.dot(if dk.rotation { wn } else { wf });
                m[dk.coord * n + ci] += x;
                if dk.coord != ci {
                    m[ci * n + dk.coord] += x;
                }
            }
        }
    }
}

/// The column `ci` of `M` below frame `i`: the unit-motion wrench `(wn, wf)` at frame `i`
/// carried down to the ground, projected on every partial twist on the way (both orders
/// of each pair; on the diagonal, a coordinate that moves two frames of one chain, the
/// two turns of a mount on a beam bending in two planes, gets both cross terms).
#[inline(always)]
fn carry_column(data: &Data, w: &Work, m: &mut [f64], i: usize, ci: usize, mut wn: V3, mut wf: V3) {
    let n = data.n_q;
    let mut k = i;
    while data.frames[k].parent != 0 {
        let fk = &data.frames[k];
        (wn, wf) = wrench_to_parent(&w.rot[k], w.trans[k], fk.at_origin, wn, wf);
        k = fk.parent;
        let fr = &data.frames[k];
        if let Some(dk) = fr.dof {
            let x = dk.axis.dot(if dk.rotation { wn } else { wf });
            m[dk.coord * n + ci] += x;
            m[ci * n + dk.coord] += x;
        }
        if let Some(sp) = &fr.spin {
            for l in 0..3 {
                m[sp.speeds[l] * n + ci] += wn[l];
                m[ci * n + sp.speeds[l]] += wn[l];
            }
            if let Some((_, ls)) = sp.lin {
                for l in 0..3 {
                    m[ls[l] * n + ci] += wf[l];
                    m[ci * n + ls[l]] += wf[l];
                }
            }
        }
        if fr.mount.is_some() {
            project_mount(fr, &w.mount_lin[k], wn, wf, |c, x| {
                m[c * n + ci] += x;
                m[ci * n + c] += x;
            });
        }
    }
}

/// `f` = generalized active forces (springs, dampers, generalized forces, modal
/// stiffness) less the bias forces.
fn active_forces(data: &Data, bias: &[f64], values: &Values, q: &[f64], qd: &[f64], f: &mut [f64]) {
    for (fi, b) in f.iter_mut().zip(bias) {
        *fi = -b;
    }
    for &(c, k, rest) in &data.springs {
        f[c] -= k * (q[c] - rest);
    }
    for &(c, cd) in &data.dampers {
        f[c] -= cd * qd[c];
    }
    for &(c, h) in &data.gen_forces {
        f[c] += values.get(h);
    }
    for &(i, j, k) in &data.stiffness {
        f[i] -= k * q[j];
    }
}

impl PointScratch {
    /// Buffers for up to `nl` local coordinates and `nm` modes.
    fn new(nl: usize, nm: usize) -> PointScratch {
        PointScratch {
            d: vec![V3::ZERO; nl],
            u: vec![0.0; nm],
            ud: vec![0.0; nm],
            bu: vec![0.0; nm],
            bud: vec![0.0; nm],
        }
    }

    /// Gathers the modal coordinates and rates of a beam.
    #[inline]
    fn gather(&mut self, g: &BeamGeom, q: &[f64], qd: &[f64]) {
        gather(g, q, qd, &mut self.u, &mut self.ud);
    }

    /// [`beam_point`] on the gathered modal state.
    #[inline]
    fn beam_point(&mut self, g: &BeamGeom, feat: &[f64]) -> (f64, V3, V3) {
        beam_point(
            g,
            feat,
            &self.u,
            &self.ud,
            &mut self.bu,
            &mut self.bud,
            &mut self.d,
        )
    }

    /// A slider's position `ρ` and bias relative acceleration `ρ̈`; its partial
    /// velocities (those of its base's modes, then its own) go to `d`.
    fn slider(
        &mut self,
        base: &Base,
        offset: f64,
        dir: &Direction,
        coord: usize,
        q: &[f64],
        qd: &[f64],
    ) -> (V3, V3) {
        let (rho0, rdd0, nb) = match base {
            Base::Rigid(r) => (*r, V3::ZERO, 0),
            Base::Beam { geom, feat } => {
                self.gather(geom, q, qd);
                let (_, rho, rdd) = self.beam_point(geom, feat);
                (rho, rdd, geom.n())
            }
        };
        let tau = offset + q[coord];
        match dir {
            Direction::Fixed(e) => {
                self.d[nb] = *e;
                (rho0 + tau * *e, rdd0)
            }
            Direction::Normal { axis, defl, slope } => {
                // n(α) = −sin α e_a + cos α e_d, n' = dn/dα, n'' = −n.
                let (mut a, mut ad) = (0.0, 0.0);
                for (k, s) in slope.iter().enumerate() {
                    a += s * self.u[k];
                    ad += s * self.ud[k];
                }
                let (nrm, dn) = beam_normal(*axis, *defl, a);
                for (k, s) in slope.iter().enumerate() {
                    self.d[k] += (tau * s) * dn;
                }
                self.d[nb] = nrm;
                let sd = qd[coord];
                (
                    rho0 + tau * nrm,
                    rdd0 - (tau * ad * ad) * nrm + (2.0 * sd * ad) * dn,
                )
            }
        }
    }
}

/// The local normal `n(α) = −sin α e_axis + cos α e_defl` of a beam deflected by the
/// angle `α`, and its derivative `dn/dα`.
#[inline]
pub fn beam_normal(axis: usize, defl: usize, alpha: f64) -> (V3, V3) {
    let (sa, ca) = alpha.sin_cos();
    let mut nrm = V3::ZERO;
    nrm[axis] = -sa;
    nrm[defl] = ca;
    let mut dn = V3::ZERO;
    dn[axis] = -ca;
    dn[defl] = -sa;
    (nrm, dn)
}

/// Modal coordinates and rates of a beam.
#[inline]
pub fn gather(g: &BeamGeom, q: &[f64], qd: &[f64], u: &mut [f64], ud: &mut [f64]) {
    for (k, &c) in g.coords.iter().enumerate() {
        u[k] = q[c];
        ud[k] = qd[c];
    }
}

/// A beam point from its features: the constant feature `s`, the position `ρ` and the
/// bias relative acceleration `ρ̈` (q̈ = 0); the partial velocities `∂ρ/∂u_k` go to `d`.
#[inline]
pub fn beam_point(
    g: &BeamGeom,
    feat: &[f64],
    u: &[f64],
    ud: &[f64],
    bu: &mut [f64],
    bud: &mut [f64],
    d: &mut [V3],
) -> (f64, V3, V3) {
    let n = g.n();
    let phi = &feat[2..2 + n];
    let mut rho = V3::ZERO;
    let mut rdd = V3::ZERO;
    let mut axial = feat[1];
    if g.fore {
        // ρ_a = x − ½ uᵀ B u, ∂ρ_a/∂u_k = −(B u)_k, ρ̈_a = −u̇ᵀ B u̇.
        let (mut quad, mut quad_d) = (0.0, 0.0);
        for k in 0..n {
            let (mut a, mut b) = (0.0, 0.0);
            // (Pairs of modes in different planes have the feature 0.)
            for j in 0..n {
                let bkj = feat[g.pair[k * n + j]];
                a += bkj * u[j];
                b += bkj * ud[j];
            }
            bu[k] = a;
            bud[k] = b;
            quad += a * u[k];
            quad_d += b * ud[k];
        }
        axial -= 0.5 * quad;
        rdd[g.axis] = -quad_d;
    }
    rho[g.axis] = axial;
    for k in 0..n {
        rho[g.mode_axis[k]] += phi[k] * u[k];
        let mut dk = V3::ZERO;
        if g.fore {
            dk[g.axis] = -bu[k];
        }
        dk[g.mode_axis[k]] = phi[k];
        d[k] = dk;
    }
    (feat[0], rho, rdd)
}

/// Where the terms of an element's points go.
struct Acc<'a> {
    inertia: &'a mut Inertia,
    ext_n: V3,
    ext_f: V3,
    bias: &'a mut [f64],
    m: &'a mut [f64],
    n: usize,
    cf: &'a mut [V3],
    cn: &'a mut [V3],
}

impl Acc<'_> {
    /// One point of weight `w`, constant feature `s`, at `rho` with bias relative
    /// acceleration `rdd` and partial velocities `d` (of the coordinates `local`).
    #[allow(clippy::too_many_arguments, reason = "one point's kinematics")]
    #[inline]
    fn point(
        &mut self,
        fs: &FrameState<'_>,
        w: f64,
        s: f64,
        rho: V3,
        rdd: V3,
        d: &[V3],
        local: &[usize],
    ) {
        let mut rd = V3::ZERO;
        for (dk, &k) in d.iter().zip(local) {
            rd += fs.qd[k] * *dk;
        }
        let e = 2.0 * fs.omega.cross(rd) + rdd;
        self.inertia.add_point(w, s, rho);
        self.ext_f += (w * s) * e;
        self.ext_n += w * rho.cross(e);
        let ab = s * fs.acc + fs.alpha.cross(rho) + fs.omega.cross(fs.omega.cross(rho)) + e;
        let n = self.n;
        for (j, &kj) in local.iter().enumerate() {
            let wd = w * d[j];
            self.bias[kj] += wd.dot(ab);
            self.m[kj * n + kj] += wd.dot(d[j]);
            for l in j + 1..local.len() {
                let x = wd.dot(d[l]);
                self.m[kj * n + local[l]] += x;
                self.m[local[l] * n + kj] += x;
            }
            self.cf[j] += s * wd;
            self.cn[j] += rho.cross(wd);
        }
    }
}

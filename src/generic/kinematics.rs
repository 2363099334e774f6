//! Kinematics in the ground frame, on numbers: absolute rotations and origins of the
//! frames with their angular velocities and velocities (and accelerations, given `q̈`),
//! the named points (fixed in their frames or material points of beams), and the
//! potential energy (springs, modal stiffness, gravity on every mass at its current
//! position). Gravity is not in these accelerations: they are the true ones.

use super::bind::{Base, Data, Direction, Kind, PointAt};
use super::dynamics::beam_point;
use super::spatial::{M3, V3};

/// Buffers of the kinematics, sized at bind time.
pub struct Kin {
    /// Rotation frame → ground.
    rot: Vec<M3>,
    /// Origin, ground coordinates.
    origin: Vec<V3>,
    /// Angular velocity, ground coordinates.
    omega: Vec<V3>,
    /// Velocity of the origin, ground coordinates.
    vel: Vec<V3>,
    /// Angular acceleration, ground coordinates.
    alpha: Vec<V3>,
    /// Acceleration of the origin, ground coordinates.
    acc: Vec<V3>,
    /// Modal coordinates, rates, `B u`, `B u̇` and partial velocities of one beam point.
    u: Vec<f64>,
    ud: Vec<f64>,
    bu: Vec<f64>,
    bud: Vec<f64>,
    d: Vec<V3>,
    /// Values of the spring laws.
    laws: crate::formulas::Values,
}

impl Kin {
    /// The rotation frame → ground of frame `f` (after [`frames`]).
    pub fn rotation(&self, f: usize) -> M3 {
        self.rot[f]
    }

    /// Buffers for `data`.
    pub fn new(data: &Data) -> Kin {
        let nf = data.frames.len();
        let z = vec![V3::ZERO; nf];
        let nm = data.max_modes;
        Kin {
            rot: vec![M3::IDENTITY; nf],
            origin: z.clone(),
            omega: z.clone(),
            vel: z.clone(),
            alpha: z.clone(),
            acc: z,
            u: vec![0.0; nm],
            ud: vec![0.0; nm],
            bu: vec![0.0; nm],
            bud: vec![0.0; nm],
            d: vec![V3::ZERO; nm.max(data.max_local)],
            laws: crate::formulas::Values::new(),
        }
    }
}

/// The frames' poses at `q`; with `qd` their velocities, with `qdd` too their
/// accelerations.
pub fn frames(data: &Data, k: &mut Kin, q: &[f64], qd: Option<&[f64]>, qdd: Option<&[f64]>) {
    for i in 1..data.frames.len() {
        let fr = &data.frames[i];
        if let Some(mt) = &fr.mount {
            mounted(k, i, fr.parent, mt, q, qd, qdd);
            continue;
        }
        let (rel, d) = match fr.dof {
            _ if fr.spin.is_some() => {
                let r = fr.spin.as_ref().map_or(M3::IDENTITY, |s| s.rotation(q));
                let rel = if fr.fixed_rot_identity {
                    r
                } else {
                    fr.fixed_rot.mul_mat(&r)
                };
                let d = (fr.spin.as_ref()).map_or(fr.fixed_trans, |s| {
                    s.offset(&fr.fixed_rot, fr.fixed_trans, q)
                });
                (rel, d)
            }
            Some(dof) if dof.rotation => {
                let r = M3::rotation(dof.axis, dof.unit, q[dof.coord]);
                let rel = if fr.fixed_rot_identity {
                    r
                } else {
                    fr.fixed_rot.mul_mat(&r)
                };
                (rel, fr.fixed_trans)
            }
            Some(dof) => (fr.fixed_rot, fr.fixed_trans + q[dof.coord] * dof.axis),
            None => (fr.fixed_rot, fr.fixed_trans),
        };
        let p = fr.parent;
        let rp = k.rot[p];
        let ri = rp.mul_mat(&rel);
        let r = rp.mul_vec(d);
        k.rot[i] = ri;
        k.origin[i] = k.origin[p] + r;
        let Some(qd) = qd else { continue };
        let (wp, vp) = (k.omega[p], k.vel[p]);
        let (mut w, mut v) = (wp, vp + wp.cross(r));
        // The joint's axis in ground coordinates: child axes for a turn, parent axes for a
        // slide.
        let joint = fr.dof.map(|dof| {
            let e = if dof.rotation {
                ri.mul_vec(dof.axis)
            } else {
                rp.mul_vec(dof.axis)
            };
            (dof, e)
        });
        if let Some((dof, e)) = joint {
            if dof.rotation {
                w += qd[dof.coord] * e;
            } else {
                v += qd[dof.coord] * e;
            }
        }
        // A rotation with body speeds: its relative angular velocity, in ground axes.
        let spin = fr.spin.as_ref().map(|s| ri.mul_vec(s.rate(qd)));
        if let Some(x) = spin {
            w += x;
        }
        // Body velocity speeds: the origin's relative velocity R_N←i v.
        let rv = fr.spin.as_ref().map(|s| ri.mul_vec(s.velocity(qd)));
        if let Some(x) = rv {
            v += x;
        }
        k.omega[i] = w;
        k.vel[i] = v;
        let Some(qdd) = qdd else { continue };
        let ap = k.alpha[p];
        let mut al = ap;
        let mut ac = k.acc[p] + ap.cross(r) + wp.cross(wp.cross(r));
        if let (Some(sp), Some(x)) = (&fr.spin, spin) {
            let acc = ri.mul_vec(V3(sp.speeds.map(|k| qdd[k])));
            al += acc + wp.cross(x);
            if let (Some((_, ls)), Some(rv)) = (sp.lin, rv) {
                // 2 ω_p × ṙ + R (v̇ + ω_rel × v).
                let (vb, rate) = (sp.velocity(qd), sp.rate(qd));
                let vd = V3(ls.map(|k| qdd[k]));
                ac += 2.0 * wp.cross(rv) + ri.mul_vec(vd + rate.cross(vb));
            }
        }
        if let Some((dof, e)) = joint {
            let rate = qd[dof.coord] * e;
            if dof.rotation {
                al += qdd[dof.coord] * e + wp.cross(rate);
            } else {
                ac += 2.0 * wp.cross(rate) + qdd[dof.coord] * e;
            }
        }
        k.alpha[i] = al;
        k.acc[i] = ac;
    }
}

/// [`frames`] for frame `i` (parent `p`), which follows the material point `mt` of a beam.
fn mounted(
    k: &mut Kin,
    i: usize,
    p: usize,
    mt: &super::bind::MountData,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
) {
    let n = mt.geom.n();
    let (mut th, mut thd, mut thdd) = (0.0, 0.0, 0.0);
    for (j, &c) in mt.geom.coords.iter().enumerate() {
        k.u[j] = q[c];
        k.ud[j] = qd.map_or(0.0, |v| v[c]);
        th += mt.slope[j] * k.u[j];
        thd += mt.slope[j] * k.ud[j];
        thdd += mt.slope[j] * qdd.map_or(0.0, |v| v[c]);
    }
    let (rho, bias) = if mt.translate {
        let (_, rho, bias) = beam_point(
            &mt.geom,
            &mt.feat,
            &k.u[..n],
            &k.ud[..n],
            &mut k.bu,
            &mut k.bud,
            &mut k.d,
        );
        (rho, bias)
    } else {
        k.d[..n].fill(V3::ZERO);
        (V3::ZERO, V3::ZERO)
    };
    let mut e = V3::ZERO;
    e[mt.normal] = 1.0;
    let rel = M3::rotation(e, Some(mt.normal), th);
    let rp = k.rot[p];
    let ri = rp.mul_mat(&rel);
    let r = rp.mul_vec(rho);
    k.rot[i] = ri;
    k.origin[i] = k.origin[p] + r;
    if qd.is_none() {
        return;
    }
    let (mut rd, mut rdd) = (V3::ZERO, bias);
    for (j, &c) in mt.geom.coords.iter().enumerate() {
        rd += k.ud[j] * k.d[j];
        rdd += qdd.map_or(0.0, |v| v[c]) * k.d[j];
    }
    let (wp, vp) = (k.omega[p], k.vel[p]);
    let axis = ri.mul_vec(e);
    let rdg = rp.mul_vec(rd);
    k.omega[i] = wp + thd * axis;
    k.vel[i] = vp + wp.cross(r) + rdg;
    if qdd.is_none() {
        return;
    }
    let ap = k.alpha[p];
    k.alpha[i] = ap + wp.cross(thd * axis) + thdd * axis;
    k.acc[i] =
        k.acc[p] + ap.cross(r) + wp.cross(wp.cross(r)) + 2.0 * wp.cross(rdg) + rp.mul_vec(rdd);
}

/// Where point `p` is in its frame, with its velocity and acceleration relative to the
/// frame (zero without `qd`, resp. `qdd`).
fn local(
    data: &Data,
    k: &mut Kin,
    p: usize,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
) -> (V3, V3, V3) {
    local_at(&data.points[p].at, k, q, qd, qdd)
}

/// [`local`] of a point given by where it is.
fn local_at(
    at: &PointAt,
    k: &mut Kin,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
) -> (V3, V3, V3) {
    match at {
        PointAt::Rigid(at) => (*at, V3::ZERO, V3::ZERO),
        PointAt::Beam { geom, feat } => {
            let (_, rho, bias) = beam_at(geom, feat, q, qd, k);
            let (mut rd, mut rdd) = (V3::ZERO, bias);
            for (j, &c) in geom.coords.iter().enumerate() {
                rd += k.ud[j] * k.d[j];
                if let Some(a) = qdd {
                    rdd += a[c] * k.d[j];
                }
            }
            if qdd.is_none() {
                rdd = V3::ZERO;
            }
            (rho, rd, rdd)
        }
    }
}

/// Positions of the named points (after [`frames`] at `q`).
pub fn point_positions(data: &Data, k: &mut Kin, q: &[f64], out: &mut [[f64; 3]]) {
    for (p, o) in out.iter_mut().enumerate() {
        let f = data.points[p].frame;
        let (rho, _, _) = local(data, k, p, q, None, None);
        *o = (k.origin[f] + k.rot[f].mul_vec(rho)).0;
    }
}

/// Velocities of the named points (after [`frames`] at `q`, `qd`).
pub fn point_velocities(data: &Data, k: &mut Kin, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]) {
    for (p, o) in out.iter_mut().enumerate() {
        let f = data.points[p].frame;
        let (rho, rd, _) = local(data, k, p, q, Some(qd), None);
        let r = k.rot[f].mul_vec(rho);
        *o = (k.vel[f] + k.omega[f].cross(r) + k.rot[f].mul_vec(rd)).0;
    }
}

/// Accelerations of the named points (after [`frames`] at `q`, `qd`, `qdd`).
pub fn point_accelerations(
    data: &Data,
    k: &mut Kin,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    out: &mut [[f64; 3]],
) {
    for (p, o) in out.iter_mut().enumerate() {
        let f = data.points[p].frame;
        let (rho, rd, rdd) = local(data, k, p, q, Some(qd), Some(qdd));
        let (r, w) = (k.rot[f].mul_vec(rho), k.omega[f]);
        let a = k.acc[f]
            + k.alpha[f].cross(r)
            + w.cross(w.cross(r))
            + 2.0 * w.cross(k.rot[f].mul_vec(rd))
            + k.rot[f].mul_vec(rdd);
        *o = a.0;
    }
}

/// Rotations of the bodies (after [`frames`] at `q`).
pub fn body_rotations(data: &Data, k: &Kin, out: &mut [[[f64; 3]; 3]]) {
    for (o, &f) in out.iter_mut().zip(&data.bodies) {
        *o = k.rot[f].0;
    }
}

/// Angular velocities of the bodies (after [`frames`] at `q`, `qd`).
pub fn body_angular_velocities(data: &Data, k: &Kin, out: &mut [[f64; 3]]) {
    for (o, &f) in out.iter_mut().zip(&data.bodies) {
        *o = k.omega[f].0;
    }
}

/// Potential energy at `q`: springs, modal stiffness, springs between points, bushings,
/// and gravity on the rigid masses and on every element at its current position (calls
/// [`frames`] once when one of the last three needs it).
pub fn potential_energy(data: &Data, k: &mut Kin, q: &[f64]) -> f64 {
    let mut v = 0.0;
    for &(c, stiffness, rest) in &data.springs {
        v += 0.5 * stiffness * (q[c] - rest).powi(2);
    }
    let g = data.gravity;
    if !(data.point_springs.is_empty() && data.bushings.is_empty() && g == V3::ZERO) {
        // The rates are not read: the energies are of the positions only.
        frames(data, k, q, Some(q), None);
    }
    for st in point_springs(data, k, q, q) {
        v += st.energy;
    }
    for &(i, j, kij) in &data.stiffness {
        v += 0.5 * kij * q[i] * q[j];
    }
    for b in &data.bushings {
        let st = bushing_state(b, k, false);
        v += (0..6)
            .map(|i| 0.5 * b.k[i] * st.y[i] * st.y[i])
            .sum::<f64>();
    }
    if g == V3::ZERO {
        return v;
    }
    // −g · Σ (m o + R h) over the frames, with the elements' mass and first moment.
    let mut mass = vec![0.0; data.frames.len()];
    let mut moment = vec![V3::ZERO; data.frames.len()];
    for (i, r) in data.rigid.iter().enumerate() {
        mass[i] = r.m;
        moment[i] = r.h;
    }
    for el in &data.elements {
        let (m, h) = element_moment(el, q, k);
        mass[el.frame] += m;
        moment[el.frame] += h;
    }
    for i in 1..data.frames.len() {
        let pos = mass[i] * k.origin[i] + k.rot[i].mul_vec(moment[i]);
        v -= g.dot(pos);
    }
    v
}

/// The modal coordinates of `geom` at `q` into `k.u` and their rates (`qd`, or zero) into
/// `k.ud`, and the material point of features `feat`: `s`, its position in the frame and
/// its bias acceleration, as [`beam_point`] gives them (its partial velocities in `k.d`).
fn beam_at(
    geom: &super::bind::BeamGeom,
    feat: &[f64],
    q: &[f64],
    qd: Option<&[f64]>,
    k: &mut Kin,
) -> (f64, V3, V3) {
    let n = geom.n();
    for (j, &c) in geom.coords.iter().enumerate() {
        k.u[j] = q[c];
        k.ud[j] = qd.map_or(0.0, |v| v[c]);
    }
    beam_point(
        geom,
        feat,
        &k.u[..n],
        &k.ud[..n],
        &mut k.bu,
        &mut k.bud,
        &mut k.d,
    )
}

/// A slider absorber's attachment point `R` and particle `P` at `q`, in its frame's
/// coordinates.
fn slider_points(
    base: &Base,
    offset: f64,
    dir: &Direction,
    coord: usize,
    q: &[f64],
    k: &mut Kin,
) -> (V3, V3) {
    let rho0 = match base {
        Base::Rigid(r) => *r,
        Base::Beam { geom, feat } => beam_at(geom, feat, q, None, k).1,
    };
    let tau = offset + q[coord];
    let rho = match dir {
        Direction::Fixed(e) => rho0 + tau * *e,
        Direction::Normal { axis, defl, slope } => {
            let a: f64 = slope.iter().zip(&k.u).map(|(s, u)| s * u).sum();
            rho0 + tau * super::dynamics::beam_normal(*axis, *defl, a).0
        }
    };
    (rho0, rho)
}

/// The attachment point `R` and the particle `P` of every slider absorber, in ground
/// coordinates (after [`frames`] at `q`), in the order of the model's absorbers.
pub fn slider_positions(data: &Data, k: &mut Kin, q: &[f64]) -> Vec<([f64; 3], [f64; 3])> {
    let mut out = Vec::new();
    for el in &data.elements {
        if let Kind::Slider {
            base,
            offset,
            dir,
            coord,
            ..
        } = &el.kind
        {
            let (r, p) = slider_points(base, *offset, dir, *coord, q, k);
            let (rot, o) = (k.rot[el.frame], k.origin[el.frame]);
            out.push(((o + rot.mul_vec(r)).0, (o + rot.mul_vec(p)).0));
        }
    }
    out
}

/// Where each load acts and its force, both in ground coordinates (after [`frames`] at
/// `q`, with `values` of the formulas at the state), in the order of the model's loads.
pub fn load_arrows(
    data: &Data,
    k: &mut Kin,
    values: &crate::formulas::Values,
    q: &[f64],
) -> Vec<([f64; 3], [f64; 3])> {
    let mut out = Vec::with_capacity(data.loads.len());
    for ld in &data.loads {
        let f = V3([
            values.get(ld.force[0]),
            values.get(ld.force[1]),
            values.get(ld.force[2]),
        ]);
        let (rot, o) = (k.rot[ld.frame], k.origin[ld.frame]);
        let (at, force) = match &ld.beam {
            None => (ld.at, f),
            Some(bl) => {
                // The section's turns at the material point, as the forcing takes them.
                let mut r = M3::IDENTITY;
                for (normal, coefs) in &bl.turns {
                    let theta: f64 = coefs.iter().map(|&(c, s)| s * q[c]).sum();
                    let mut e = V3::ZERO;
                    e[*normal] = 1.0;
                    r = r.mul_mat(&M3::rotation(e, Some(*normal), theta));
                }
                let rho = beam_at(&bl.geom, &bl.feat, q, None, k).1;
                (rho, if bl.section { r.mul_vec(f) } else { f })
            }
        };
        let ground = match ld.components_in {
            Some(c) => k.rot[c].mul_vec(force),
            None => rot.mul_vec(force),
        };
        out.push(((o + rot.mul_vec(at)).0, ground.0));
    }
    out
}

/// Origins of the bodies' frames in ground coordinates (after [`frames`] at `q`).
pub fn body_origins(data: &Data, k: &Kin, out: &mut [[f64; 3]]) {
    for (o, &f) in out.iter_mut().zip(&data.bodies) {
        *o = k.origin[f].0;
    }
}

/// Mass and first moment (about its frame's origin, frame coordinates) of an element at
/// `q`.
fn element_moment(el: &super::bind::Element, q: &[f64], k: &mut Kin) -> (f64, V3) {
    match &el.kind {
        Kind::Points {
            geom,
            weights,
            feats,
        } => {
            let (mut m, mut h) = (0.0, V3::ZERO);
            for (j, &w) in weights.iter().enumerate() {
                let (s, rho, _) = beam_at(
                    geom,
                    &feats[j * geom.stride..(j + 1) * geom.stride],
                    q,
                    None,
                    k,
                );
                m += w * s * s;
                h += (w * s) * rho;
            }
            (m, h)
        }
        Kind::Slider {
            mass,
            base,
            offset,
            dir,
            coord,
        } => {
            let (_, rho) = slider_points(base, *offset, dir, *coord, q, k);
            (*mass, *mass * rho)
        }
    }
}

/// The state of the springs between points (after [`frames`] at `q`, `qd`): for each, its
/// energy and tension (`½ k (L − rest)²` and `k (L − rest) + c L̇`, or its own law's) and,
/// per end, the frame, the point's position in it and the unit vector from end 1 to end 2
/// in ground coordinates.
pub fn point_springs(data: &Data, k: &mut Kin, q: &[f64], qd: &[f64]) -> Vec<SpringState> {
    data.point_springs
        .iter()
        .map(|s| {
            let mut pos = [V3::ZERO; 2];
            let mut vel = [V3::ZERO; 2];
            let mut rho = [V3::ZERO; 2];
            for (e, end) in s.ends.iter().enumerate() {
                let f = end.frame;
                let (r, rd, _) = local_at(&end.at, k, q, Some(qd), None);
                let rg = k.rot[f].mul_vec(r);
                pos[e] = k.origin[f] + rg;
                vel[e] = k.vel[f] + k.omega[f].cross(rg) + k.rot[f].mul_vec(rd);
                rho[e] = r;
            }
            let d = pos[1] - pos[0];
            let len = d.dot(d).sqrt();
            let e = (1.0 / len) * d;
            let rate = e.dot(vel[1] - vel[0]);
            let stretch = len - s.rest;
            let (tension, energy) = match s.law {
                Some((t, e)) => {
                    data.spring_laws
                        .eval(0.0, &[stretch], &[rate], &[], &[], &mut k.laws);
                    (k.laws.get(t), e.map_or(0.0, |e| k.laws.get(e)))
                }
                None => (s.k * stretch + s.c * rate, 0.5 * s.k * stretch * stretch),
            };
            SpringState {
                energy,
                tension,
                rot: [k.rot[s.ends[0].frame], k.rot[s.ends[1].frame]],
                rho,
                dir: e,
            }
        })
        .collect()
}

/// The deflection `y = (δ, θ)` of a bushing and its rate (zero without `qd`), after
/// [`frames`]; and the matrix `E` of `ω_rel = E θ̇` (first frame's axes), the rotation of
/// the first frame, and the second end's point relative to the first frame's origin.
pub struct BushingState {
    pub y: [f64; 6],
    pub yd: [f64; 6],
    pub e: M3,
    pub rot1: M3,
    pub r: V3,
}

/// The state of bushing `b` (after [`frames`] at `q`, with `qd` when `rates`).
pub fn bushing_state(b: &super::bind::BushingData, k: &Kin, rates: bool) -> BushingState {
    let ((f1, a1), (f2, a2)) = (b.ends[0], b.ends[1]);
    let (r1, r2) = (k.rot[f1], k.rot[f2]);
    let p1 = k.origin[f1] + r1.mul_vec(a1);
    let p2 = k.origin[f2] + r2.mul_vec(a2);
    let d = p2 - p1;
    let delta = r1.tr_mul_vec(d);
    // R = R_1ᵀ R_2 = Rx(α) Ry(β) Rz(γ).
    let mut rr = [[0.0; 3]; 3];
    for (i, row) in rr.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|m| r1.0[m][i] * r2.0[m][j]).sum();
        }
    }
    let alpha = f64::atan2(-rr[1][2], rr[2][2]);
    let beta = f64::atan2(rr[0][2], (rr[1][2] * rr[1][2] + rr[2][2] * rr[2][2]).sqrt());
    let gamma = f64::atan2(-rr[0][1], rr[0][0]);
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    // Columns e_x, Rx(α) e_y, Rx(α) Ry(β) e_z.
    let e = M3([[1.0, 0.0, sb], [0.0, ca, -sa * cb], [0.0, sa, ca * cb]]);
    let mut yd = [0.0; 6];
    if rates {
        // δ̇ = R_1ᵀ (v_2 − v_1) − ω_1 × δ (first frame's axes); θ̇ = E⁻¹ R_1ᵀ (ω_2 − ω_1).
        let v1 = k.vel[f1] + k.omega[f1].cross(r1.mul_vec(a1));
        let v2 = k.vel[f2] + k.omega[f2].cross(r2.mul_vec(a2));
        let w1 = r1.tr_mul_vec(k.omega[f1]);
        let dd = r1.tr_mul_vec(v2 - v1) - w1.cross(delta);
        let wr = r1.tr_mul_vec(k.omega[f2] - k.omega[f1]);
        // E⁻¹ w: γ̇ = w_z'/(cβ) ... solved by the 3×3 system.
        let th = solve3(&e, wr);
        yd = [dd[0], dd[1], dd[2], th[0], th[1], th[2]];
    }
    BushingState {
        y: [delta[0], delta[1], delta[2], alpha, beta, gamma],
        yd,
        e,
        rot1: r1,
        r: r1.tr_mul_vec(p2 - k.origin[f1]),
    }
}

/// `x` with `m x = b` (`m` is well conditioned away from `β = ±π/2`; NaN where singular).
pub fn solve3(m: &M3, b: V3) -> V3 {
    let a = nalgebra::Matrix3::from_fn(|i, j| m.0[i][j]);
    match a.lu().solve(&nalgebra::Vector3::from(b.0)) {
        Some(x) => V3([x[0], x[1], x[2]]),
        None => V3([f64::NAN; 3]),
    }
}

/// One spring between points at a state ([`point_springs`]).
pub struct SpringState {
    /// The potential energy it stores.
    pub energy: f64,
    pub tension: f64,
    /// Rotation frame → ground of each end's frame.
    pub rot: [M3; 2],
    /// Each end's position in its frame.
    pub rho: [V3; 2],
    /// Unit vector from end 1 to end 2, ground coordinates.
    pub dir: V3,
}

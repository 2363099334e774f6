//! Physics checks of the generated models: closed forms, an independent Lagrange
//! derivation, SPD mass matrices, energy and momentum conservation, impulses.

use kanegen_models::{
    MODELS, Model, double_pendulum as dp, soft_capture_2joint as sc2, soft_capture_3joint as sc3,
};

use crate::reference::{bian2017 as a_ref, double_pendulum as dp_ref, soft_capture as sc_ref};
use crate::support::{Rng, params_with, rel_diff, rk4_step};

#[test]
fn double_pendulum_matches_closed_form() {
    let mut rng = Rng::new(1);
    for _ in 0..200 {
        let p = dp::Params {
            m1: rng.uniform(0.2, 3.0),
            l1: rng.uniform(0.2, 2.0),
            m2: rng.uniform(0.2, 3.0),
            l2: rng.uniform(0.2, 2.0),
            g: rng.uniform(0.0, 12.0),
        };
        let rp = dp_ref::Params {
            m1: p.m1,
            l1: p.l1,
            m2: p.m2,
            l2: p.l2,
            g: p.g,
        };
        let b = dp::Bound::new(p);
        let q = [rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0)];
        let qd = [rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0)];
        let tau = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
        let m = dp::mass_matrix(&b, &q);
        let m_ref = dp_ref::mass_matrix(&rp, q);
        assert!(
            rel_diff(m.as_flattened(), m_ref.as_flattened()) < 1e-13,
            "{m:?} vs {m_ref:?}"
        );
        let f = dp::forcing(&b, 0.0, &q, &qd, &tau);
        let f_ref = dp_ref::forcing(&rp, q, qd);
        let f_ref = [f_ref[0] + tau[0], f_ref[1] + tau[1]];
        assert!(rel_diff(&f, &f_ref) < 1e-12, "{f:?} vs {f_ref:?}");
        let a = dp::qdd(&b, 0.0, &q, &qd, &[0.0, 0.0]);
        let a_ref = dp_ref::qdd(&rp, q, qd);
        assert!(rel_diff(&a, &a_ref) < 1e-11, "{a:?} vs {a_ref:?}");
        let (ke, pe) = dp_ref::energy(&rp, q, qd);
        assert!((dp::kinetic_energy(&b, &q, &qd) - ke).abs() < 1e-12 * ke.abs().max(1.0));
        // Potential energies may differ by a constant only; both are zero at q = 0.
        let pe0 = dp_ref::energy(&rp, [0.0, 0.0], [0.0, 0.0]).1;
        assert!(
            (dp::potential_energy(&b, &q) - dp::potential_energy(&b, &[0.0, 0.0]) - (pe - pe0))
                .abs()
                < 1e-12 * pe.abs().max(1.0)
        );
        let tip = dp::point_positions(&b, &q)[0];
        let tip_ref = [
            p.l1 * q[0].cos() + p.l2 * (q[0] + q[1]).cos(),
            p.l1 * q[0].sin() + p.l2 * (q[0] + q[1]).sin(),
            0.0,
        ];
        assert!(rel_diff(&tip, &tip_ref) < 1e-14);
    }
}

/// Random System B parameters, as generated-model parameters and as the reference's spec.
fn soft_capture_case(
    rng: &mut Rng,
    mut spec: sc_ref::Spec,
) -> (Vec<(&'static str, f64)>, sc_ref::Spec) {
    spec.base_mass = rng.uniform(50.0, 300.0);
    spec.base_inertia = [
        rng.uniform(30.0, 60.0),
        rng.uniform(30.0, 60.0),
        rng.uniform(40.0, 80.0),
    ];
    spec.seg_mass = rng.uniform(2.0, 10.0);
    spec.seg_inertia = [
        rng.uniform(3.0, 6.0),
        rng.uniform(3.0, 6.0),
        rng.uniform(1.0, 3.0),
    ];
    spec.seg_length = rng.uniform(0.5, 1.5);
    spec.d1 = [0.0, 0.0, rng.uniform(0.2, 0.8)];
    spec.k_rot = rng.uniform(10.0, 60.0);
    spec.k_lin = rng.uniform(10.0, 60.0);
    spec.c = rng.uniform(0.0, 5.0);
    let set = vec![
        ("m0", spec.base_mass),
        ("I0x", spec.base_inertia[0]),
        ("I0y", spec.base_inertia[1]),
        ("I0z", spec.base_inertia[2]),
        ("ms", spec.seg_mass),
        ("Isx", spec.seg_inertia[0]),
        ("Isy", spec.seg_inertia[1]),
        ("Isz", spec.seg_inertia[2]),
        ("L", spec.seg_length),
        ("d1", spec.d1[2]),
        ("k_rot", spec.k_rot),
        ("k_lin", spec.k_lin),
        ("c", spec.c),
    ];
    (set, spec)
}

fn random_state(rng: &mut Rng, spec: &sc_ref::Spec) -> (Vec<f64>, Vec<f64>) {
    let n = spec.n_coords();
    let mut q = rng.vec(n, -0.6, 0.6);
    // Keep the base pitch away from the X-Y-Z sequence's singularity is not needed for
    // the equations themselves, but keeps the matrices well conditioned for comparison.
    q[4] = rng.uniform(-0.8, 0.8);
    let qd = rng.vec(n, -1.0, 1.0);
    (q, qd)
}

fn check_against_reference(model: &dyn Model, base: sc_ref::Spec, seed: u64, cases: usize) {
    let mut rng = Rng::new(seed);
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..cases {
        let (set, spec) = soft_capture_case(&mut rng, base.clone());
        let b = model.bind(&params_with(model, &set));
        let (q, qd) = random_state(&mut rng, &spec);
        let load: [f64; 6] = std::array::from_fn(|_| rng.uniform(-50.0, 50.0));
        let n = q.len();
        let t = rng.uniform(0.0, 10.0);
        let (mut m, mut f, mut a) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n]);
        b.mass_matrix(&q, &mut m);
        b.forcing(t, &q, &qd, &load, &mut f);
        b.qdd(t, &q, &qd, &load, &mut a);
        let m_ref = sc_ref::mass_matrix(&spec, &q);
        let m_ref: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| m_ref[(i, j)])
            .collect();
        let f_ref = sc_ref::forcing(&spec, &q, &qd, load);
        let a_ref = sc_ref::qdd(&spec, &q, &qd, load);
        worst.0 = worst.0.max(rel_diff(&m, &m_ref));
        worst.1 = worst.1.max(rel_diff(&f, f_ref.as_slice()));
        worst.2 = worst.2.max(rel_diff(&a, a_ref.as_slice()));
        let mut end = [[0.0; 3]];
        b.point_positions(&q, &mut end);
        assert!(rel_diff(&end[0], &sc_ref::end_point(&spec, &q)) < 1e-13);
        let ke_ref = sc_ref::kinetic_energy(&spec, &q, &qd);
        assert!((b.kinetic_energy(&q, &qd) - ke_ref).abs() < 1e-12 * ke_ref);
        let pe_ref = sc_ref::potential_energy(&spec, &q);
        assert!((b.potential_energy(&q) - pe_ref).abs() < 1e-12 * pe_ref.max(1.0));
    }
    assert!(
        worst.0 < 1e-12 && worst.1 < 1e-11 && worst.2 < 1e-10,
        "worst relative differences (M, f, qdd): {worst:?}"
    );
}

#[test]
fn soft_capture_2joint_matches_lagrange_reference() {
    check_against_reference(&sc2::MODEL, sc_ref::Spec::two_joint(), 2, 100);
}

#[test]
fn soft_capture_3joint_matches_lagrange_reference() {
    check_against_reference(&sc3::MODEL, sc_ref::Spec::general(3), 3, 40);
}

#[test]
fn mass_matrix_symmetric_positive_definite_at_random_states() {
    let mut rng = Rng::new(4);
    for model in MODELS {
        // Speeds that are not the rates (a quaternion base): tests/all/speeds.rs.
        if model.speeds() != model.coordinates() {
            continue;
        }
        let b = model.bind(&model.default_parameters());
        let n = model.coordinates().len();
        for _ in 0..200 {
            let q = rng.vec(n, -3.0, 3.0);
            let mut m = vec![0.0; n * n];
            b.mass_matrix(&q, &mut m);
            for i in 0..n {
                for j in 0..n {
                    assert_eq!(
                        m[i * n + j],
                        m[j * n + i],
                        "{}: M not symmetric",
                        model.name()
                    );
                }
            }
            // Cholesky succeeds exactly when M is positive definite.
            let mut a = vec![0.0; n];
            b.qdd(
                0.0,
                &q,
                &vec![0.0; n],
                &vec![0.0; model.inputs().len()],
                &mut a,
            );
            assert!(
                a.iter().all(|x| x.is_finite()),
                "{}: M not positive definite at {q:?}",
                model.name()
            );
        }
    }
}

/// Parameters that make each shipped model conservative (no dashpots).
fn undamped(model: &dyn Model) -> Vec<f64> {
    let set: &[(&str, f64)] = match model.name() {
        "soft_capture_2joint" | "soft_capture_3joint" => &[("c", 0.0)],
        "bian2017" => &[("c", 0.0), ("c11", 0.0)],
        "bian2017_no_absorber" => &[("c11", 0.0)],
        // Its thruster is a follower load: off.
        "spatial_beam" => &[
            ("Fx", 0.0),
            ("Fy", 0.0),
            ("Fz", 0.0),
            ("Tx", 0.0),
            ("Ty", 0.0),
            ("Tz", 0.0),
        ],
        _ => &[],
    };
    params_with(model, set)
}

#[test]
fn energy_constant_along_undamped_unloaded_trajectories() {
    let mut rng = Rng::new(5);
    for model in MODELS {
        // Speeds that are not the rates (a quaternion base): tests/all/speeds.rs.
        if model.speeds() != model.coordinates() {
            continue;
        }
        let b = model.bind(&undamped(*model));
        let n = model.coordinates().len();
        let ni = model.inputs().len();
        let mut q = rng.vec(n, -0.5, 0.5);
        let mut qd = rng.vec(n, -1.0, 1.0);
        let energy = |q: &[f64], qd: &[f64]| b.kinetic_energy(q, qd) + b.potential_energy(q);
        let e0 = energy(&q, &qd);
        // Relative to the energy's parts (a stiff beam's elastic energy dwarfs its kinetic
        // one), whose rounding the sum carries.
        let scale = (b.kinetic_energy(&q, &qd).abs() + b.potential_energy(&q).abs()).max(1e-6);
        // A step that resolves the highest natural frequency (at q = 0) keeps RK4's own
        // energy error below the bound: h ω_max ≤ 0.005.
        let lin = model.bind(&undamped(*model));
        let at = kanegen::analysis::linear::OperatingPoint {
            t: 0.0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            u: vec![0.0; ni],
        };
        let lin = kanegen::analysis::linear::linearize(lin.as_ref(), &at, &[]).unwrap();
        let w_max = kanegen::analysis::linear::frequencies(&lin)
            .unwrap()
            .into_iter()
            .filter(|w| w.is_finite())
            .fold(0.0f64, f64::max);
        let h = 2.5e-4f64.min(0.005 / w_max);
        let steps = (1.0 / h).ceil() as usize;
        let mut drift = 0.0f64;
        for k in 0..steps {
            (q, qd) = rk4_step(b.as_ref(), k as f64 * h, &q, &qd, &|_| vec![0.0; ni], h);
            drift = drift.max((energy(&q, &qd) - e0).abs() / scale);
        }
        assert!(
            drift < 1e-8,
            "{}: energy drift {drift:e} over 1 s",
            model.name()
        );
    }
}

/// The damped model has internal dashpots only, so momentum is still conserved.
#[test]
fn soft_capture_momentum_constant_without_loads() {
    let mut rng = Rng::new(6);
    for (model, spec) in [
        (&sc2::MODEL as &dyn Model, sc_ref::Spec::two_joint()),
        (&sc3::MODEL, sc_ref::Spec::general(3)),
    ] {
        let spec = sc_ref::Spec { c: 5.0, ..spec };
        let b = model.bind(&params_with(model, &[("c", 5.0)]));
        let (mut q, mut qd) = random_state(&mut rng, &spec);
        let p0 = sc_ref::linear_momentum(&spec, &q, &qd);
        let h0 = sc_ref::angular_momentum_about_com(&spec, &q, &qd);
        let h = 1e-3;
        for k in 0..1000 {
            (q, qd) = rk4_step(b.as_ref(), k as f64 * h, &q, &qd, &|_| vec![0.0; 6], h);
        }
        let p1 = sc_ref::linear_momentum(&spec, &q, &qd);
        let h1 = sc_ref::angular_momentum_about_com(&spec, &q, &qd);
        assert!(
            rel_diff(&p1, &p0) < 1e-9,
            "{}: linear momentum {p0:?} → {p1:?}",
            model.name()
        );
        assert!(
            rel_diff(&h1, &h0) < 1e-9,
            "{}: angular momentum {h0:?} → {h1:?}",
            model.name()
        );
    }
}

fn rx(a: f64) -> [[f64; 3]; 3] {
    [
        [1.0, 0.0, 0.0],
        [0.0, a.cos(), -a.sin()],
        [0.0, a.sin(), a.cos()],
    ]
}
fn ry(a: f64) -> [[f64; 3]; 3] {
    [
        [a.cos(), 0.0, a.sin()],
        [0.0, 1.0, 0.0],
        [-a.sin(), 0.0, a.cos()],
    ]
}
fn rz(a: f64) -> [[f64; 3]; 3] {
    [
        [a.cos(), -a.sin(), 0.0],
        [a.sin(), a.cos(), 0.0],
        [0.0, 0.0, 1.0],
    ]
}
fn mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}
fn apply(a: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// System B kinematics for the impulse check: rotation of the last segment, the system
/// centre of mass (2-joint reference instance, default parameters).
fn two_joint_frames(q: &[f64]) -> ([[f64; 3]; 3], [f64; 3]) {
    let (ms, m0, l) = (8.0, 200.0, 1.0);
    let mut r = mul(&mul(&rx(q[3]), &ry(q[4])), &rz(q[5]));
    let mut o = [q[0], q[1], q[2]];
    let mut g = o.map(|x| m0 * x);
    for k in 0..2 {
        let j = &q[6 + 4 * k..10 + 4 * k];
        let d = [0.0, 0.0, if k == 0 { 0.5 } else { l } + j[3]];
        let off = apply(&r, &d);
        o = [o[0] + off[0], o[1] + off[1], o[2] + off[2]];
        r = mul(&r, &mul(&mul(&rx(j[0]), &ry(j[1])), &rz(j[2])));
        let c = apply(&r, &[0.0, 0.0, l / 2.0]);
        for i in 0..3 {
            g[i] += ms * (o[i] + c[i]);
        }
    }
    (r, g.map(|x| x / (m0 + 2.0 * ms)))
}

/// A 0.01 s load on the last segment changes linear momentum by the impulse of the force
/// and angular momentum about the system's centre of mass by the impulse of its moment.
#[test]
fn soft_capture_momentum_changes_by_the_impulse_of_a_short_load() {
    let spec = sc_ref::Spec::two_joint();
    let model = &sc2::MODEL;
    let b = model.bind(&model.default_parameters());
    let mut rng = Rng::new(7);
    let load: [f64; 6] = std::array::from_fn(|_| rng.uniform(-50.0, 50.0));
    let (mut q, mut qd) = random_state(&mut rng, &spec);
    let p0 = sc_ref::linear_momentum(&spec, &q, &qd);
    let h0 = sc_ref::angular_momentum_about_com(&spec, &q, &qd);
    // Rate of change of the momenta due to the load, at a state.
    let rates = |q: &[f64]| -> [f64; 6] {
        let (r, g) = two_joint_frames(q);
        let f = apply(&r, &[load[0], load[1], load[2]]);
        let m = apply(&r, &[load[3], load[4], load[5]]);
        let mut end = [[0.0; 3]];
        b.point_positions(q, &mut end);
        let arm = [end[0][0] - g[0], end[0][1] - g[1], end[0][2] - g[2]];
        let t = cross(&arm, &f);
        [f[0], f[1], f[2], t[0] + m[0], t[1] + m[1], t[2] + m[2]]
    };
    let (h, steps) = (1e-4, 100);
    let mut impulse = [0.0; 6];
    for k in 0..steps {
        // Simpson's rule on each step, with the midpoint from a half step.
        let r0 = rates(&q);
        let (qm, _) = rk4_step(
            b.as_ref(),
            k as f64 * h,
            &q,
            &qd,
            &|_| load.to_vec(),
            h / 2.0,
        );
        let rm = rates(&qm);
        (q, qd) = rk4_step(b.as_ref(), k as f64 * h, &q, &qd, &|_| load.to_vec(), h);
        let r1 = rates(&q);
        for i in 0..6 {
            impulse[i] += h / 6.0 * (r0[i] + 4.0 * rm[i] + r1[i]);
        }
    }
    let p1 = sc_ref::linear_momentum(&spec, &q, &qd);
    let h1 = sc_ref::angular_momentum_about_com(&spec, &q, &qd);
    let dp: Vec<f64> = (0..3).map(|i| p1[i] - p0[i]).collect();
    let dh: Vec<f64> = (0..3).map(|i| h1[i] - h0[i]).collect();
    assert!(
        rel_diff(&dp, &impulse[..3]) < 1e-9,
        "ΔP {dp:?} vs impulse {:?}",
        &impulse[..3]
    );
    assert!(
        rel_diff(&dh, &impulse[3..]) < 1e-8,
        "ΔH {dh:?} vs moment impulse {:?}",
        &impulse[3..]
    );
}

/// The emitted code (after CSE and bind-time hoisting) computes exactly the derived
/// expressions: compare against direct evaluation of the derivation's DAG.
#[test]
fn emitted_code_equals_the_derivation() {
    let mut rng = Rng::new(8);
    for model in MODELS {
        // Speeds that are not the rates (a quaternion base): tests/all/speeds.rs.
        if model.speeds() != model.coordinates() {
            continue;
        }
        let mut m = kanegen_frontend::model::load(model.source(), model.origin()).unwrap();
        let eq = kanegen_derive::kane::derive(&mut m);
        let n = m.n_q();
        let b = model.bind(&model.default_parameters());
        for _ in 0..20 {
            let q = rng.vec(n, -1.0, 1.0);
            let qd = rng.vec(n, -1.0, 1.0);
            let u = rng.vec(m.inputs.len(), -5.0, 5.0);
            let t = rng.uniform(0.0, 5.0);
            let mut vals = m.default_symbol_values();
            for (i, c) in m.coords.iter().enumerate() {
                vals[c.q.index()] = q[i];
                vals[c.u.index()] = qd[i];
            }
            for (i, (_, s)) in m.inputs.iter().enumerate() {
                vals[s.index()] = u[i];
            }
            vals[m.time.index()] = t;
            let mut ev = kanegen_frontend::symbolic::Evaluator::new(&m.arena, &vals);
            let mm: Vec<f64> = eq
                .mass_matrix
                .iter()
                .flatten()
                .map(|&e| ev.eval(e))
                .collect();
            let ff: Vec<f64> = eq.forcing.iter().map(|&e| ev.eval(e)).collect();
            let (mut mg, mut fg) = (vec![0.0; n * n], vec![0.0; n]);
            b.mass_matrix(&q, &mut mg);
            b.forcing(t, &q, &qd, &u, &mut fg);
            assert!(rel_diff(&mg, &mm) < 1e-13, "{}: M", model.name());
            assert!(rel_diff(&fg, &ff) < 1e-12, "{}: f", model.name());
        }
    }
}

/// Point accelerations are the time derivatives of point velocities along any path:
/// check on `q(t) = q + q̇ t + q̈ t²/2` by a central difference at `t = 0`.
#[test]
fn point_accelerations_are_derivatives_of_point_velocities() {
    let mut rng = Rng::new(9);
    for model in MODELS {
        // Speeds that are not the rates (a quaternion base): tests/all/speeds.rs.
        if model.speeds() != model.coordinates() {
            continue;
        }
        let b = model.bind(&model.default_parameters());
        let n = model.coordinates().len();
        let np = model.points().len();
        for _ in 0..10 {
            let (q, qd, qdd) = (
                rng.vec(n, -1.0, 1.0),
                rng.vec(n, -1.0, 1.0),
                rng.vec(n, -1.0, 1.0),
            );
            let at = |t: f64| {
                let qt: Vec<f64> = (0..n)
                    .map(|i| q[i] + qd[i] * t + qdd[i] * t * t / 2.0)
                    .collect();
                let vt: Vec<f64> = (0..n).map(|i| qd[i] + qdd[i] * t).collect();
                let mut v = vec![[0.0; 3]; np];
                b.point_velocities(&qt, &vt, &mut v);
                v
            };
            let h = 1e-5;
            let (vp, vm) = (at(h), at(-h));
            let mut acc = vec![[0.0; 3]; np];
            b.point_accelerations(&q, &qd, &qdd, &mut acc);
            for k in 0..np {
                let fd: Vec<f64> = (0..3).map(|i| (vp[k][i] - vm[k][i]) / (2.0 * h)).collect();
                assert!(
                    rel_diff(&acc[k], &fd) < 1e-7,
                    "{}: {:?} vs {fd:?}",
                    model.name(),
                    acc[k]
                );
            }
        }
    }
}

/// Point velocities are the time derivatives of point positions along `q + q̇ t`.
#[test]
fn point_velocities_are_derivatives_of_point_positions() {
    let mut rng = Rng::new(10);
    for model in MODELS {
        // Speeds that are not the rates (a quaternion base): tests/all/speeds.rs.
        if model.speeds() != model.coordinates() {
            continue;
        }
        let b = model.bind(&model.default_parameters());
        let n = model.coordinates().len();
        let np = model.points().len();
        for _ in 0..10 {
            let (q, qd) = (rng.vec(n, -1.0, 1.0), rng.vec(n, -1.0, 1.0));
            let at = |t: f64| {
                let qt: Vec<f64> = (0..n).map(|i| q[i] + qd[i] * t).collect();
                let mut p = vec![[0.0; 3]; np];
                b.point_positions(&qt, &mut p);
                p
            };
            let h = 1e-5;
            let (pp, pm) = (at(h), at(-h));
            let mut v = vec![[0.0; 3]; np];
            b.point_velocities(&q, &qd, &mut v);
            for k in 0..np {
                let fd: Vec<f64> = (0..3).map(|i| (pp[k][i] - pm[k][i]) / (2.0 * h)).collect();
                assert!(
                    rel_diff(&v[k], &fd) < 1e-7,
                    "{}: {:?} vs {fd:?}",
                    model.name(),
                    v[k]
                );
            }
        }
    }
}

/// Random System A parameters around the reference values (including the absorber's `r`).
fn bian_case(rng: &mut Rng) -> (Vec<(&'static str, f64)>, a_ref::Params) {
    let p = a_ref::Params {
        l1: rng.uniform(0.5, 1.5),
        m1: rng.uniform(5.0, 30.0),
        l2: rng.uniform(0.6, 1.4),
        m2: rng.uniform(0.2, 0.8),
        ei2: rng.uniform(4.0, 12.0),
        mb: rng.uniform(0.05, 0.4),
        r: 0.0,
        m: rng.uniform(0.02, 0.2),
        sa: rng.uniform(0.02, 0.1),
        k: rng.uniform(5.0, 30.0),
        c: rng.uniform(0.0, 0.02),
        c11: rng.uniform(0.0, 0.01),
    };
    let p = a_ref::Params {
        r: rng.uniform(0.1, 0.95) * p.l2,
        ..p
    };
    let set = vec![
        ("l1", p.l1),
        ("m1", p.m1),
        ("l2", p.l2),
        ("m2", p.m2),
        ("EI2", p.ei2),
        ("mB", p.mb),
        ("r", p.r),
        ("m", p.m),
        ("sa", p.sa),
        ("k", p.k),
        ("c", p.c),
        ("c11", p.c11),
    ];
    (set, p)
}

#[test]
fn bian2017_matches_lagrange_reference() {
    let model = kanegen_models::find("bian2017").unwrap();
    let mut rng = Rng::new(11);
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for case in 0..60 {
        let (set, p) = if case == 0 {
            (
                Vec::new(),
                a_ref::Params {
                    k: 15.550490003624141,
                    ..a_ref::Params::reference()
                },
            )
        } else {
            bian_case(&mut rng)
        };
        let b = model.bind(&params_with(model, &set));
        let q = [
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.03, 0.03),
        ];
        let qd = [
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        ];
        let tau = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
        let (mut m, mut f, mut a) = (vec![0.0; 16], vec![0.0; 4], vec![0.0; 4]);
        b.mass_matrix(&q, &mut m);
        b.forcing(0.0, &q, &qd, &tau, &mut f);
        b.qdd(0.0, &q, &qd, &tau, &mut a);
        let m_ref = a_ref::mass_matrix(&p, q);
        worst.0 = worst.0.max(rel_diff(&m, m_ref.as_flattened()));
        worst.1 = worst.1.max(rel_diff(&f, &a_ref::forcing(&p, q, qd, tau)));
        worst.2 = worst.2.max(rel_diff(&a, &a_ref::qdd(&p, q, qd, tau)));
        let (ke, pe) = a_ref::energy(&p, q, qd);
        assert!(
            (b.kinetic_energy(&q, &qd) - ke).abs() < 1e-12 * ke.max(1e-3),
            "kinetic energy"
        );
        assert!(
            (b.potential_energy(&q) - pe).abs() < 1e-12 * pe.max(1e-6),
            "potential energy"
        );
        let mut tip = [[0.0; 3]];
        b.point_positions(&q, &mut tip);
        assert!(
            rel_diff(&tip[0][..2], &a_ref::tip_position(&p, q)) < 1e-13,
            "tip"
        );
    }
    assert!(
        worst.0 < 1e-12 && worst.1 < 1e-11 && worst.2 < 1e-10,
        "worst relative differences (M, f, qdd): {worst:?}"
    );
}

#[test]
fn bian2017_no_absorber_matches_lagrange_reference() {
    let model = kanegen_models::find("bian2017_no_absorber").unwrap();
    let mut rng = Rng::new(12);
    for _ in 0..60 {
        let (set, p) = bian_case(&mut rng);
        let set: Vec<(&str, f64)> = set
            .into_iter()
            .filter(|(n, _)| model.parameters().contains(n))
            .collect();
        let b = model.bind(&params_with(model, &set));
        let q = [
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-0.1, 0.1),
        ];
        let qd = [
            rng.uniform(-2.0, 2.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-1.0, 1.0),
        ];
        let tau = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
        let (mut m, mut f, mut a) = (vec![0.0; 9], vec![0.0; 3], vec![0.0; 3]);
        b.mass_matrix(&q, &mut m);
        b.forcing(0.0, &q, &qd, &tau, &mut f);
        b.qdd(0.0, &q, &qd, &tau, &mut a);
        assert!(rel_diff(&m, a_ref::mass_matrix_no_absorber(&p, q).as_flattened()) < 1e-12);
        assert!(rel_diff(&f, &a_ref::forcing_no_absorber(&p, q, qd, tau)) < 1e-11);
        assert!(rel_diff(&a, &a_ref::qdd_no_absorber(&p, q, qd, tau)) < 1e-10);
    }
}

/// Body rotations against the spec's rotation sequence (System B) and the closed form
/// (double pendulum).
#[test]
fn body_rotations_match_the_definitions() {
    let mut rng = Rng::new(13);
    let b = sc2::MODEL.bind(&sc2::MODEL.default_parameters());
    let dp_b = dp::Bound::default();
    for _ in 0..20 {
        let q = rng.vec(14, -1.0, 1.0);
        let mut r = vec![[[0.0; 3]; 3]; 3];
        b.body_rotations(&q, &mut r);
        let (r_ref, _) = two_joint_frames(&q);
        assert!(rel_diff(r[2].as_flattened(), r_ref.as_flattened()) < 1e-14);
        let qq = [q[0], q[1]];
        let rd = dp::body_rotations(&dp_b, &qq)[1];
        assert!(rel_diff(rd.as_flattened(), rz(qq[0] + qq[1]).as_flattened()) < 1e-14);
    }
}

/// Springs between points (`forces: - between: [...]`): on a slider the tension of a
/// spring from the ground's origin to the slider, `−k (x − L0) − c ẋ`, is the closed form;
/// on a double pendulum with a spring-dashpot between its links the derived forcing equals
/// the generic solver's, and without damping the energy (the spring's included) is
/// conserved along a run.
#[test]
fn springs_between_points() {
    use kanegen::generic::Generic;
    use kanegen_frontend::symbolic::Evaluator;
    use kanegen_models::Model as _;
    let slider = "parameters: {k: 30, c: 0.7, L0: 0.4}\nbodies:\n  - {name: cart, mass: 2, inertia: [1, 1, 1]}\njoints:\n  - {name: rail, kind: prismatic, parent: ground, child: cart, axis: x, coordinate: x}\nforces:\n  - {between: [{body: ground}, {body: cart, at: [0, 0, 0]}], stiffness: k, damping: c, rest: L0}\n";
    let g = Generic::load(slider, "models/slider.yaml").unwrap();
    let b = g.bind(&g.default_parameters());
    let mut m = kanegen_frontend::model::load(slider, "models/slider.yaml").unwrap();
    let eq = kanegen_derive::kane::derive(&mut m);
    for (x, xd) in [(1.3, 0.2), (0.5, -1.0), (2.0, 0.0)] {
        let want = -30.0 * (x - 0.4) - 0.7 * xd;
        let mut f = [0.0];
        b.forcing(0.0, &[x], &[xd], &[], &mut f);
        assert!(
            (f[0] - want).abs() < 1e-12 * want.abs().max(1.0),
            "generic {} vs {want}",
            f[0]
        );
        let mut vals = m.default_symbol_values();
        vals[m.coords[0].q.index()] = x;
        vals[m.coords[0].u.index()] = xd;
        let mut ev = Evaluator::new(&m.arena, &vals);
        let derived = ev.eval(eq.forcing[0]);
        assert!(
            (derived - want).abs() < 1e-12 * want.abs().max(1.0),
            "derived {derived} vs {want}"
        );
        let pe = ev.eval(eq.potential_energy);
        assert!((pe - 15.0 * (x - 0.4) * (x - 0.4)).abs() < 1e-12, "{pe}");
        assert!((b.potential_energy(&[x]) - pe).abs() < 1e-12);
    }
    // Between the links of a double pendulum.
    let dp = std::fs::read_to_string("models/double_pendulum.yaml").unwrap();
    let src = dp.replace(
        "forces:\n",
        "forces:\n  - {between: [{body: link1, at: [0.5, 0, 0]}, {body: link2, at: [1, 0, 0]}], stiffness: 40, damping: 0.5, rest: 0.8}\n",
    );
    assert!(src.contains("between"), "the edit must apply");
    let g = Generic::load(&src, "models/dp_spring.yaml").unwrap();
    let b = g.bind(&g.default_parameters());
    let mut m = kanegen_frontend::model::load(&src, "models/dp_spring.yaml").unwrap();
    let eq = kanegen_derive::kane::derive(&mut m);
    for (q, qd) in [([0.3, 0.9], [1.0, -0.4]), ([-1.2, 2.0], [0.1, 0.7])] {
        let mut f = [0.0; 2];
        b.forcing(0.0, &q, &qd, &[0.0, 0.0], &mut f);
        let mut vals = m.default_symbol_values();
        for k in 0..2 {
            vals[m.coords[k].q.index()] = q[k];
            vals[m.coords[k].u.index()] = qd[k];
        }
        let mut ev = Evaluator::new(&m.arena, &vals);
        for (k, (&e, &fk)) in eq.forcing.iter().zip(&f).enumerate() {
            let d = ev.eval(e);
            assert!(
                (d - fk).abs() < 1e-11 * d.abs().max(1.0),
                "row {k}: {d} vs {fk}"
            );
        }
        assert!((ev.eval(eq.potential_energy) - b.potential_energy(&q)).abs() < 1e-11);
    }
    // Undamped, the total energy stays: a run of the generic solver.
    let drift = crate::support::energy_drift_of_run(
        "dp_spring",
        &src.replace("damping: 0.5", "damping: 0"),
        "{q1: 0.3, q2: 0.9, q1_d: 1}",
        3.0,
    );
    assert!(drift < 1e-8, "energy drift {drift:e}");
}

/// Springs between points with a law of their own (`tension` of `stretch` and `rate`,
/// `energy` of `stretch`): on a slider the generalized force is `−T(x − L0, ẋ)` and the
/// potential energy the law's, through the derivation and the generic solver; on a double
/// pendulum the two agree at random states; without the rate term the energy (the law's
/// included) is conserved along a run; the errors are clear.
#[test]
fn springs_between_points_with_a_law_of_their_own() {
    use kanegen::generic::Generic;
    use kanegen_frontend::symbolic::Evaluator;
    use kanegen_models::Model as _;
    let law = "tension: \"k*stretch + k3*stretch^3 + c*rate*abs(rate)\", energy: \"k*stretch^2/2 + k3*stretch^4/4\"";
    let slider = format!(
        "parameters: {{k: 30, k3: 500, c: 0.7, L0: 0.4, stretch: 9}}\nbodies:\n  - {{name: cart, mass: 2, inertia: [1, 1, 1]}}\njoints:\n  - {{name: rail, kind: prismatic, parent: ground, child: cart, axis: x, coordinate: x}}\nforces:\n  - {{between: [{{body: ground}}, {{body: cart, at: [0, 0, 0]}}], {law}, rest: L0}}\n"
    );
    let g = Generic::load(&slider, "models/slider.yaml").unwrap();
    let b = g.bind(&g.default_parameters());
    let mut m = kanegen_frontend::model::load(&slider, "models/slider.yaml").unwrap();
    let eq = kanegen_derive::kane::derive(&mut m);
    for (x, xd) in [(1.3, 0.2), (0.5, -1.0), (0.1, 0.3)] {
        // A parameter named `stretch` is not the spring's stretch in the law.
        let s = x - 0.4;
        let want = -(30.0 * s + 500.0 * s * s * s + 0.7 * xd * f64::abs(xd));
        let want_pe = 15.0 * s * s + 125.0 * s.powi(4);
        let mut f = [0.0];
        b.forcing(0.0, &[x], &[xd], &[], &mut f);
        assert!(
            (f[0] - want).abs() < 1e-12 * want.abs().max(1.0),
            "generic {} vs {want}",
            f[0]
        );
        let mut vals = m.default_symbol_values();
        vals[m.coords[0].q.index()] = x;
        vals[m.coords[0].u.index()] = xd;
        let mut ev = Evaluator::new(&m.arena, &vals);
        let derived = ev.eval(eq.forcing[0]);
        assert!(
            (derived - want).abs() < 1e-12 * want.abs().max(1.0),
            "derived {derived} vs {want}"
        );
        let pe = ev.eval(eq.potential_energy);
        assert!(
            (pe - want_pe).abs() < 1e-12 * want_pe.max(1.0),
            "{pe} vs {want_pe}"
        );
        assert!((b.potential_energy(&[x]) - pe).abs() < 1e-12 * pe.max(1.0));
    }
    // Between the links of a double pendulum, at random states: derivation = generic.
    let dp = std::fs::read_to_string("models/double_pendulum.yaml").unwrap();
    let src = dp.replace(
        "forces:\n",
        "forces:\n  - {between: [{body: link1, at: [0.5, 0, 0]}, {body: link2, at: [1, 0, 0]}], tension: \"40*stretch + 300*stretch^3 + 0.5*rate\", energy: \"20*stretch^2 + 75*stretch^4\", rest: 0.8}\n",
    );
    assert!(src.contains("between"), "the edit must apply");
    let w = crate::generic::agrees_with_symbolic(&src, 91);
    println!(
        "double pendulum with a cubic spring: M {:.1e}, f {:.1e}",
        w.m, w.f
    );
    // Without the rate term the energy stays: a run of the generic solver.
    let drift = crate::support::energy_drift_of_run(
        "dp_law",
        &src.replace(" + 0.5*rate", ""),
        "{q1: 0.3, q2: 0.9, q1_d: 1}",
        3.0,
    );
    assert!(drift < 1e-8, "energy drift {drift:e}");
    // Errors.
    let bad = |entry: &str| {
        let src = slider.replace(&format!("{law}, rest: L0"), entry);
        kanegen_derive::generate(&src, "models/bad.yaml")
            .unwrap_err()
            .to_string()
    };
    for (entry, want) in [
        (
            "tension: \"k*stretch\", stiffness: k, rest: L0",
            "`stiffness` and `tension` both give",
        ),
        (
            "stiffness: k, energy: \"k*stretch^2\", rest: L0",
            "`energy` goes with `tension`",
        ),
        (
            "tension: \"k*stretch\", energy: \"rate^2\", rest: L0",
            "not of its `rate`",
        ),
        ("tension: \"k*stretch + x\", rest: L0", "unknown name `x`"),
        ("rest: L0", "needs `stiffness`, or a `tension` law"),
    ] {
        let e = bad(entry);
        assert!(e.contains(want), "{entry}: {e}");
    }
}

/// Bushings (six-DOF spring-dampers between two frames): on a slider and on a hinge the
/// generalized force is `−k x − c ẋ` and `−k_z θ − c_z θ̇` with the energy `½ k x²`; a
/// free body held to the ground by a bushing, and a double pendulum with one between its
/// links, agree between the derivation (the gradient of the bushing's energy) and the
/// generic solver (its wrench on the two frames); undamped, a tumbling body held by a
/// bushing keeps its energy.
#[test]
fn bushings_between_frames() {
    use kanegen::generic::Generic;
    use kanegen_models::Model as _;
    let one = |joint: &str| {
        format!(
            "parameters: {{kx: 30, kz: 4, c: 0.7}}\nbodies:\n  - {{name: b, mass: 2, inertia: [1, 1, 1]}}\njoints:\n  - {{name: j, {joint}, parent: ground, child: b, coordinate: q}}\nforces:\n  - {{bushing: [{{body: ground}}, {{body: b}}], stiffness: [kx, 1, 1, 1, 1, kz], damping: [c, 0, 0, 0, 0, 2*c]}}\n"
        )
    };
    for (joint, k, c) in [
        ("kind: prismatic, axis: x", 30.0, 0.7),
        ("kind: revolute, axis: z", 4.0, 1.4),
    ] {
        let src = one(joint);
        let g = Generic::load(&src, "models/bushing.yaml").unwrap();
        let b = g.bind(&g.default_parameters());
        for (x, xd) in [(0.3, 0.2), (-0.5, 1.0)] {
            let mut f = [0.0];
            b.forcing(0.0, &[x], &[xd], &[], &mut f);
            let want = -k * x - c * xd;
            assert!((f[0] - want).abs() < 1e-12, "{joint}: {} vs {want}", f[0]);
            assert!((b.potential_energy(&[x]) - 0.5 * k * x * x).abs() < 1e-12);
        }
        crate::generic::agrees_with_symbolic(&src, 93);
    }
    // A free body held at an offset point, with gravity, and a bushing between the links
    // of a double pendulum.
    let free = "parameters: {k: 50, kr: 8}\ngravity: [0, 0, -9.81]\nbodies:\n  - {name: b, mass: 2, inertia: [0.3, 0.4, 0.5], com: [0.1, 0.05, 0]}\njoints:\n  - {name: j, kind: free, parent: ground, child: b, coordinates: [x, y, z, a, bb, c]}\nforces:\n  - {bushing: [{body: ground, at: [0.2, 0, 0.1]}, {body: b, at: [0.2, 0, 0.1]}], stiffness: [k, 2*k, 3*k, kr, 2*kr, 3*kr], damping: [0.5, 0.4, 0.3, 0.2, 0.1, 0.05]}\n";
    let w = crate::generic::agrees_with_symbolic(free, 94);
    println!("free body on a bushing: M {:.1e}, f {:.1e}", w.m, w.f);
    let dp = std::fs::read_to_string("models/double_pendulum.yaml").unwrap();
    let src = dp.replace(
        "forces:\n",
        "forces:\n  - {bushing: [{body: link1, at: [1, 0, 0]}, {body: link2, at: [0, 0, 0]}], stiffness: [10, 10, 10, 3, 3, 3], damping: [0, 0, 0, 0.1, 0.1, 0.1]}\n",
    );
    assert!(src.contains("bushing"), "the edit must apply");
    crate::generic::agrees_with_symbolic(&src, 95);
    // Undamped, the energy stays.
    let drift = crate::support::energy_drift_of_run(
        "free",
        &free.replace(", damping: [0.5, 0.4, 0.3, 0.2, 0.1, 0.05]", ""),
        "{x: 0.05, a: 0.2, bb: -0.1, c_d: 1.5, y_d: 0.3}",
        2.0,
    );
    assert!(drift < 1e-8, "energy drift {drift:e}");
    // Errors.
    let bad = |entry: &str| {
        let src = one("kind: prismatic, axis: x").replace(
            "{bushing: [{body: ground}, {body: b}], stiffness: [kx, 1, 1, 1, 1, kz], damping: [c, 0, 0, 0, 0, 2*c]}",
            entry,
        );
        kanegen_derive::generate(&src, "models/bad.yaml")
            .unwrap_err()
            .to_string()
    };
    for (entry, want) in [
        (
            "{bushing: [{body: ground}, {body: b}]}",
            "a bushing needs `stiffness`",
        ),
        (
            "{bushing: [{body: ground}, {body: b}], stiffness: [1, 2, 3]}",
            "must have 6 entries",
        ),
        (
            "{bushing: [{body: b}, {body: b}], stiffness: [1, 1, 1, 1, 1, 1]}",
            "two different bodies",
        ),
        (
            "{bushing: [{body: b}], stiffness: [1, 1, 1, 1, 1, 1]}",
            "`bushing` names two frames",
        ),
        (
            "{bushing: [{body: ground}, {body: b}], stiffness: [1, 1, 1, 1, 1, 1], rest: 1}",
            "`rest` does not belong to a bushing",
        ),
    ] {
        let e = bad(entry);
        assert!(e.contains(want), "{entry}: {e}");
    }
}

/// Joint axes written as formulas of parameters: the model equals the one with the same
/// axis written as numbers (mass matrix, forcing, kinetic and potential energy, a point's
/// position), for revolute and prismatic joints and for an axis pointing down `z`, through
/// the derivation and the generic solver, with the parameter at its default and set when
/// the model is bound.
#[test]
fn joint_axes_may_be_formulas_of_parameters() {
    use kanegen::generic::Generic;
    use kanegen_frontend::symbolic::Evaluator;
    use kanegen_models::Model as _;
    let model = |axis: &str, kind: &str, tilt: f64| {
        format!(
            "parameters: {{tilt: {tilt}}}\nbodies:\n  - {{name: a, mass: 1.5, inertia: [0.1, 0.2, 0.3], com: [0.5, 0.1, -0.2]}}\n  - {{name: b, mass: 0.7, inertia: [0.05, 0.04, 0.03], com: [0.3, 0, 0]}}\njoints:\n  - {{name: j1, kind: {kind}, parent: ground, child: a, axis: {axis}, coordinate: q1}}\n  - {{name: j2, kind: revolute, parent: a, child: b, origin: [1, 0, 0], axis: x, coordinate: q2}}\ngravity: [0, -9.81, 0]\npoints:\n  - {{name: p, body: b, at: [0.2, 0.3, 0.1]}}\n"
        )
    };
    let eval_generic = |src: &str, q: &[f64], qd: &[f64], tilt: Option<f64>| {
        let g = Generic::load(src, "models/axis.yaml").unwrap();
        let b = g.bind(&tilt.map_or_else(|| g.default_parameters(), |t| vec![t]));
        let (mut m, mut f) = (vec![0.0; 4], vec![0.0; 2]);
        b.dynamics(0.0, q, qd, &[], &mut m, &mut f);
        let mut p = vec![[0.0; 3]; 1];
        b.point_positions(q, &mut p);
        let mut v = m;
        v.extend(f);
        v.extend(p[0]);
        v.push(b.kinetic_energy(q, qd));
        v.push(b.potential_energy(q));
        v
    };
    let eval_derived = |src: &str, q: &[f64], qd: &[f64]| {
        let mut m = kanegen_frontend::model::load(src, "models/axis.yaml").unwrap();
        let eq = kanegen_derive::kane::derive(&mut m);
        let mut vals = m.default_symbol_values();
        for k in 0..2 {
            vals[m.coords[k].q.index()] = q[k];
            vals[m.coords[k].u.index()] = qd[k];
        }
        let mut ev = Evaluator::new(&m.arena, &vals);
        let mut v: Vec<f64> = eq
            .mass_matrix
            .iter()
            .flatten()
            .map(|&e| ev.eval(e))
            .collect();
        v.extend(eq.forcing.iter().map(|&e| ev.eval(e)));
        v.extend(eq.point_positions[0].iter().map(|&e| ev.eval(e)));
        v.push(ev.eval(eq.kinetic_energy));
        v.push(ev.eval(eq.potential_energy));
        v
    };
    let (q, qd) = ([0.4, -0.7], [0.7, 1.1]);
    for kind in ["revolute", "prismatic"] {
        let up: fn(f64) -> [f64; 3] = |t| [0.0, t.sin(), t.cos()];
        let down: fn(f64) -> [f64; 3] = |t| [t.sin(), 0.5, -t.cos()];
        for (formula, numbers) in [
            ("[0, sin(tilt), cos(tilt)]", up),
            ("[sin(tilt), 0.5, -cos(tilt)]", down),
        ] {
            for tilt in [0.3, 1.1] {
                let a = numbers(tilt);
                let num = format!("[{:?}, {:?}, {:?}]", a[0], a[1], a[2]);
                let sym_src = model(formula, kind, tilt);
                let num_src = model(&num, kind, tilt);
                for (what, x, y) in [
                    (
                        "generic",
                        eval_generic(&sym_src, &q, &qd, None),
                        eval_generic(&num_src, &q, &qd, None),
                    ),
                    // The axis follows a parameter set at bind time (default 0.3 here).
                    (
                        "generic, bound",
                        eval_generic(&model(formula, kind, 0.3), &q, &qd, Some(tilt)),
                        eval_generic(&num_src, &q, &qd, None),
                    ),
                    (
                        "derived",
                        eval_derived(&sym_src, &q, &qd),
                        eval_derived(&num_src, &q, &qd),
                    ),
                ] {
                    for (i, (u, w)) in x.iter().zip(&y).enumerate() {
                        assert!(
                            (u - w).abs() < 1e-12 * w.abs().max(1.0),
                            "{kind} {formula} tilt {tilt} {what} [{i}]: {u} vs {w}"
                        );
                    }
                }
            }
        }
    }
}

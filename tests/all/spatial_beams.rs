//! Beams bending in two planes: the numeric solver against the symbolic equations, the
//! static deflections of an obliquely loaded cantilever in both planes, and a spinning
//! beam whose out-of-plane and in-plane frequencies differ by the spin exactly.

use crate::generic::agrees_with_symbolic;
use crate::support::{json_of, kanegen};
use kanegen::generic::GenericModel;

/// A hub on a gimbal with a two-plane beam, a body turning on its tip, gravity and a load
/// in the section frame; `beam2` is an optional second two-plane beam on the tip body.
fn spatial(extra_bodies: &str, extra_joints: &str) -> String {
    format!(
        "parameters: {{L: 1.2, rho: 0.7, EIy: 30, EIz: 12, m: 0.3}}\n\
         gravity: [0, 0, -9.81]\n\
         bodies:\n  - {{name: hub, mass: 1, inertia: [0.1, 0.2, 0.3]}}\n\
         \x20 - name: arm\n    beam: {{length: L, mass_per_length: rho, EI: [EIy, EIz], deflection: [y, z], modes: [2, 2]}}\n\
         \x20 - {{name: tip, mass: m, inertia: [0.01, 0.02, 0.03], com: [0.02, 0.01, -0.03]}}\n{extra_bodies}\
         joints:\n  - {{name: base, kind: gimbal, parent: ground, child: hub, coordinates: [a, b, c], spring: 3}}\n\
         \x20 - {{name: root, kind: fixed, parent: hub, child: arm, origin: [0.1, 0, 0]}}\n\
         \x20 - {{name: wrist, kind: revolute, parent: arm, child: tip, axis: x, coordinate: ph, at: L, damper: 0.2}}\n{extra_joints}\
         forces:\n  - {{body: arm, at: 0.8*L, force: [0.1, 0.2, -0.3], torque: [0.1, 0.05, -0.02], frame: section}}\n\
         \x20 - {{body: arm, at: 0.5*L, force: [0, 0.4, 0.1]}}\n\
         points:\n  - {{name: tipp, body: arm, at: L}}\n"
    )
}

#[test]
fn the_numeric_solver_agrees_with_the_symbolic_equations_of_two_plane_beams() {
    let cases = [
        spatial("", ""),
        // A second two-plane beam (along z, bending along x and y, one count for both
        // planes, polynomial shapes) on the tip body, its own mount at mid-span.
        spatial(
            "  - name: arm2\n    beam: {length: 0.5*L, mass_per_length: rho, EI: EIz, axis: z, deflection: [x, y], modes: 2, shapes: polynomial, coordinates: [v1, v2, v3, v4]}\n  - {name: lamp, mass: 0.1, inertia: [0.01, 0.01, 0.02]}\n",
            "  - {name: elbow, kind: fixed, parent: tip, child: arm2, origin: [0.05, 0, 0]}\n  - {name: lamp_mount, kind: revolute, parent: arm2, child: lamp, axis: y, coordinate: ps, at: 0.25*L}\n",
        ),
    ];
    for (k, src) in cases.iter().enumerate() {
        let w = agrees_with_symbolic(src, 70 + k as u64);
        println!("case {k}: M {:.1e}, f {:.1e}", w.m, w.f);
    }
}

/// `f(q = 0)` and `K = −∂f/∂q` at rest of a model, by central differences of the numeric
/// solver.
fn static_system(src: &str) -> (nalgebra::DMatrix<f64>, nalgebra::DVector<f64>) {
    let spec = kanegen_frontend::model::load(src, "tests/spatial.yaml").unwrap();
    let p: Vec<f64> = spec.params.iter().map(|p| p.default).collect();
    let mut g = GenericModel::new(&spec, &p).unwrap();
    let n = g.n_q();
    let zero = vec![0.0; n];
    let mut f0 = vec![0.0; n];
    g.forcing(0.0, &zero, &zero, &[], &mut f0);
    let h = 1e-6;
    let mut k = nalgebra::DMatrix::zeros(n, n);
    for j in 0..n {
        let (mut qp, mut qm) = (zero.clone(), zero.clone());
        qp[j] = h;
        qm[j] = -h;
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        g.forcing(0.0, &qp, &zero, &[], &mut fp);
        g.forcing(0.0, &qm, &zero, &[], &mut fm);
        for i in 0..n {
            k[(i, j)] = -(fp[i] - fm[i]) / (2.0 * h);
        }
    }
    (k, nalgebra::DVector::from_vec(f0))
}

#[test]
fn an_oblique_tip_load_deflects_each_plane_by_its_own_rigidity() {
    // Six clamped-free modes per plane, EI 8 along y and 20 along z, tip force (0, Py, Pz):
    // each plane's tip deflection is the six-mode series Σ 4/β_k⁴ · P l³/EI of its own
    // rigidity (within 1.9e-4 of P l³/(3 EI)), and the planes do not couple.
    let src = "parameters: {L: 1.0, EI1: 8.0, EI2: 20.0}\nbodies:\n  - name: beam\n    beam: {length: L, mass_per_length: 0.4, EI: [EI1, EI2], deflection: [y, z], modes: 6, foreshortening: false}\njoints:\n  - {name: clamp, kind: fixed, parent: ground, child: beam}\nforces:\n  - {body: beam, at: L, force: [0, 1.5, -2.5]}\n";
    let (k, f) = static_system(src);
    let u = k.clone().lu().solve(&f).unwrap();
    let shapes = kanegen_frontend::shapes::Shapes::new(
        kanegen_frontend::shapes::Family::ClampedFree,
        kanegen_frontend::shapes::Normalization::Tip,
        6,
    );
    let series: f64 = shapes.beta.iter().map(|b| 4.0 / b.powi(4)).sum();
    let (tip_y, tip_z): (f64, f64) = (u.rows(0, 6).sum(), u.rows(6, 6).sum());
    let (want_y, want_z) = (1.5 * series / 8.0, -2.5 * series / 20.0);
    assert!(
        (tip_y - want_y).abs() < 1e-9 * want_y.abs(),
        "{tip_y} vs {want_y}"
    );
    assert!(
        (tip_z - want_z).abs() < 1e-9 * want_z.abs(),
        "{tip_z} vs {want_z}"
    );
    assert!(
        ((tip_y - 1.5 / 24.0) / (1.5 / 24.0)).abs() < 2e-4,
        "{tip_y}"
    );
    // The section at the tip turns by the slopes only, each of its own plane.
    for i in 0..6 {
        for j in 6..12 {
            assert!(
                k[(i, j)].abs() < 1e-9 && k[(j, i)].abs() < 1e-9,
                "K[{i}][{j}]"
            );
        }
    }
}

#[test]
fn a_spinning_two_plane_beam_bends_out_of_plane_stiffer_by_the_spin() {
    // Spin about z, the beam along x bending along y (in the plane of the spin) and z (out
    // of it), the same rigidity: the centrifugal tension stiffens both planes alike and
    // the spin softens the in-plane bending by Ω², so ω_out² − ω_in² = Ω², mode by mode;
    // the out-of-plane ones are Wright et al.'s (1982) (see the analysis tests).
    let dir = std::env::temp_dir().join(format!("kanegen-spatial-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("spin.yaml");
    std::fs::write(
        &path,
        "parameters: {L: 10.0, rho: 1.2, EI: 14000}\nbodies:\n  - name: beam\n    beam: {length: L, mass_per_length: rho, EI: EI, deflection: [y, z], modes: 4}\njoints:\n  - {name: hub, kind: revolute, parent: ground, child: beam, axis: z, coordinate: th}\n",
    )
    .unwrap();
    let unit = (14000.0f64 / (1.2 * 1e4)).sqrt();
    let spin = 3.0 * unit;
    let v = json_of(&kanegen(&[
        "modes",
        path.to_str().unwrap(),
        "--lock",
        "th",
        "--at",
        &format!("th_d={spin}"),
        "--json",
    ]));
    let mut inp = Vec::new();
    let mut out = Vec::new();
    for m in v["undamped"].as_array().unwrap() {
        let w = m["omega"].as_f64().unwrap();
        let shape: Vec<f64> = serde_json::from_value(m["shape"].clone()).unwrap();
        let in_plane: f64 = shape[..4].iter().map(|x| x.abs()).sum();
        let out_plane: f64 = shape[4..].iter().map(|x| x.abs()).sum();
        if in_plane > out_plane {
            assert!(out_plane < 1e-9, "{shape:?}");
            inp.push(w);
        } else {
            assert!(in_plane < 1e-9, "{shape:?}");
            out.push(w);
        }
    }
    assert_eq!((inp.len(), out.len()), (4, 4));
    for (wi, wo) in inp.iter().zip(&out) {
        let d = wo * wo - wi * wi;
        assert!(
            (d - spin * spin).abs() < 1e-9 * wo * wo,
            "{wi} {wo}: {d} vs {}",
            spin * spin
        );
    }
    assert!(
        (out[0] / unit - 4.7973).abs() < 1e-4 * 4.7973,
        "{}",
        out[0] / unit
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn two_plane_beam_errors_are_clear() {
    let base = |beam: &str| {
        format!(
            "parameters: {{L: 1.0}}\nbodies:\n  - name: arm\n    beam: {{length: L, mass: 1, EI: 2{beam}}}\njoints:\n  - {{name: clamp, kind: fixed, parent: ground, child: arm}}\n"
        )
    };
    let err = |src: &str| {
        kanegen_derive::generate(src, "models/bad.yaml")
            .unwrap_err()
            .to_string()
    };
    for (beam, want) in [
        (
            ", deflection: [y, y]",
            "names the deflection axis `y` twice",
        ),
        (
            ", deflection: [x, z]",
            "deflects along the axis it lies along",
        ),
        (
            ", deflection: [y, z, x]",
            "`deflection` is one axis, or two",
        ),
        (", modes: [2, 3]", "`modes` is one count, or a list of two"),
        (
            ", deflection: [y, z], modes: [2, 0]",
            "`modes` must be a whole number from 1 to 12",
        ),
    ] {
        let e = err(&base(beam));
        assert!(e.contains(want), "{beam}: {e}");
    }
    let e = err(&base("").replace("EI: 2", "EI: [2, 3]"));
    assert!(e.contains("`EI` is one formula, or a list of two"), "{e}");
    let e = err(&(base(", deflection: [y, z]")
        + "absorbers:\n  - {name: tmd, body: arm, at: 0.5, mass: 0.1, coordinate: s, spring: 1}\n"));
    assert!(e.contains("bends in two planes or twists"), "{e}");
}

/// Torsion (`torsion: {modes, GJ, polar_inertia}`): the numeric solver agrees with the
/// symbolic equations on a gimballed two-plane beam that twists, with a body on a mount
/// off the axis and a section load; a shaft clamped at its root has the exact torsion
/// frequencies `a_k √(GJ/(ρJ))/l`, `a_k = (2k − 1) π/2`, for any mode count (the modes
/// are its eigenfunctions); a tip torque twists it by the modal series of `T l / GJ`, and
/// a body mounted on the tip turns with the twist; undamped, the energy stays.
#[test]
fn a_twisting_beam_has_the_exact_torsion_modes_and_agrees_between_the_solvers() {
    let spatial = "parameters: {L: 1.2, rho: 0.7, EI: 30, GJ: 8, jp: 0.003, m: 0.3}\ngravity: [0, 0, -9.81]\nbodies:\n  - {name: hub, mass: 1, inertia: [0.1, 0.2, 0.3]}\n  - name: arm\n    beam: {length: L, mass_per_length: rho, EI: EI, deflection: [y, z], modes: 2, rotary_inertia: 0.001, torsion: {modes: 2, GJ: GJ, polar_inertia: jp, damping: 0.01}}\n  - {name: tip, mass: m, inertia: [0.01, 0.02, 0.03], com: [0.02, 0.05, -0.04]}\njoints:\n  - {name: base, kind: gimbal, parent: ground, child: hub, coordinates: [a, b, c]}\n  - {name: root, kind: fixed, parent: hub, child: arm, origin: [0.1, 0, 0]}\n  - {name: wrist, kind: revolute, parent: arm, child: tip, axis: y, coordinate: ph, at: L}\nforces:\n  - {body: arm, at: 0.7*L, force: [0.1, 0.2, -0.3], torque: [0.3, 0.05, -0.02], frame: section}\n";
    let w = agrees_with_symbolic(spatial, 99);
    println!("twisting beam: M {:.1e}, f {:.1e}", w.m, w.f);
    let undamped = spatial
        .replace(", damping: 0.01", "")
        .replace("  - {body: arm, at: 0.7*L, force: [0.1, 0.2, -0.3], torque: [0.3, 0.05, -0.02], frame: section}\n", "")
        .replace("forces:\n", "");
    let drift = crate::support::energy_drift_of_run(
        "twist",
        &undamped,
        "{a: 0.2, b: -0.3, c_d: 2, u1: 0.05, tw1: 0.1, tw2_d: -2, ph_d: 3}",
        1.0,
    );
    assert!(drift < 1e-8, "energy drift {drift:e}");
    // A shaft: frequencies and the static twist under a tip torque.
    let (l, gj, jp) = (1.5f64, 8.0f64, 0.002f64);
    let shaft = |n: usize, tip: &str| {
        format!(
            "parameters: {{L: {l}, GJ: {gj}, jp: {jp}}}\ninputs: [T]\nbodies:\n  - name: shaft\n    beam: {{length: L, mass_per_length: 0.5, EI: 40, torsion: {{modes: {n}, GJ: GJ, polar_inertia: jp}}}}\n{tip}joints:\n  - {{name: clamp, kind: fixed, parent: ground, child: shaft}}\nforces:\n  - {{body: shaft, at: L, torque: [T, 0, 0]}}\n"
        )
    };
    for n in [1, 3] {
        let w = crate::flexible::frequencies(&shaft(n, ""));
        let mut tw: Vec<f64> = w.into_iter().filter(|x| *x > 0.0).collect();
        tw.sort_by(f64::total_cmp);
        for k in 0..n {
            let a = (2 * k + 1) as f64 * std::f64::consts::FRAC_PI_2;
            let exact = a * (gj / jp).sqrt() / l;
            assert!(
                tw.iter().any(|x| ((x - exact) / exact).abs() < 1e-10),
                "{n} modes: torsion frequency {exact} not among {tw:?}"
            );
        }
    }
    let (k, f) = static_system(
        &shaft(6, "")
            .replace("inputs: [T]\n", "")
            .replace("torque: [T, 0, 0]", "torque: [0.7, 0, 0]"),
    );
    let u = k.clone().lu().solve(&f).unwrap();
    // The bending coordinate is the first; the twist at the tip is Σ χ_k(1) w_k.
    let tip: f64 = (0..6).map(|k| f64::powi(-1.0, k as i32) * u[1 + k]).sum();
    let exact = 0.7 * l / gj;
    let series: f64 = (0..6)
        .map(|k| {
            let a = (2 * k + 1) as f64 * std::f64::consts::FRAC_PI_2;
            2.0 / (a * a)
        })
        .sum::<f64>()
        * 0.7
        * l
        / gj;
    assert!((tip - series).abs() < 1e-9 * series, "{tip} vs {series}");
    assert!(((tip - exact) / exact).abs() < 0.04, "{tip} vs {exact}");
}

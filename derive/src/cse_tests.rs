//! Tests of the lowering: each rewrite and pass on a small expression (fewer operations,
//! the same values), and every shipped model's lowered programs against the expressions
//! they come from.

use rustc_hash::FxHashMap;

use super::{Env, Lowering, OpCount, Program};
use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::{Expr, ExprArena, SymbolKind};

/// A small deterministic generator (xorshift64*), uniform in `[lo, hi)`.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        lo + (hi - lo) * (x as f64 / (1u64 << 53) as f64)
    }
}

/// `|a − b|` relative to `scale` (at least the magnitude of `a`, and at least 1e-300).
fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(a.abs()).max(1e-300)
}

/// The arena of the small tests: parameters `m`, `k`, `c`; coordinates `q1`, `q2`
/// (rates `u1`, `u2`); input `F`. Symbol values are drawn per point.
struct Scratch {
    arena: ExprArena,
}

const PARAMS: [&str; 3] = ["m", "k", "c"];
const COORDS: [&str; 2] = ["q1", "q2"];
const RATES: [&str; 2] = ["u1", "u2"];

impl Scratch {
    fn new() -> Self {
        let mut arena = ExprArena::new();
        for (i, p) in PARAMS.iter().enumerate() {
            arena.symbol(p, SymbolKind::Param(i));
        }
        for (i, q) in COORDS.iter().enumerate() {
            arena.symbol(q, SymbolKind::Coord(i));
        }
        for (i, u) in RATES.iter().enumerate() {
            arena.symbol(u, SymbolKind::Speed(i));
        }
        arena.symbol("F", SymbolKind::Input(0));
        Scratch { arena }
    }

    fn parse(&mut self, text: &str) -> Expr {
        self.arena.parse_free(text).expect("test formula parses")
    }

    /// Lowers `outputs` (plain or with the rewrites and passes): the bind program, the
    /// program, and their counts.
    fn lower(&mut self, outputs: &[Expr], plain: bool) -> (Program, Program) {
        let mut low = if plain {
            Lowering::plain(&mut self.arena)
        } else {
            Lowering::new(&mut self.arena)
        };
        let p = low.program(outputs);
        let bind = low.bind_program();
        (bind, p)
    }

    /// Checks the program of `outputs` against the arena's evaluation at random points to
    /// 1e-14 relative; returns the operation counts of the plain and the optimized
    /// lowering (bind step included).
    fn check(&mut self, outputs: &[Expr]) -> (OpCount, OpCount) {
        self.check_scaled(outputs, &[])
    }

    /// [`Scratch::check`], relative to the values of `scales` where given (the size of the
    /// terms of a sum that cancels).
    fn check_scaled(&mut self, outputs: &[Expr], scales: &[Expr]) -> (OpCount, OpCount) {
        let (pb, pp) = self.lower(outputs, true);
        let (ob, op) = self.lower(outputs, false);
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for _ in 0..50 {
            let params: Vec<f64> = (0..PARAMS.len()).map(|_| rng.uniform(0.5, 2.0)).collect();
            let q: Vec<f64> = (0..COORDS.len()).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let qd: Vec<f64> = (0..RATES.len()).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let u = [rng.uniform(-5.0, 5.0)];
            let mut symbols = vec![0.0; self.arena.n_symbols()];
            let names = PARAMS.iter().zip(&params);
            let names = names
                .chain(COORDS.iter().zip(&q))
                .chain(RATES.iter().zip(&qd));
            for (name, &v) in names.chain(std::iter::once((&"F", &u[0]))) {
                symbols[self.arena.symbol_named(name).unwrap().index()] = v;
            }
            let expected: Vec<f64> = outputs
                .iter()
                .map(|&e| self.arena.eval(e, &symbols))
                .collect();
            let scale: Vec<f64> = (0..outputs.len())
                .map(|i| {
                    scales
                        .get(i)
                        .map_or(0.0, |&s| self.arena.eval(s, &symbols).abs())
                })
                .collect();
            for (bind, prog) in [(&pb, &pp), (&ob, &op)] {
                let base = Env {
                    params: &params,
                    q: &q,
                    qd: &qd,
                    u: &u,
                    ..Env::default()
                };
                let consts = bind.eval(&base);
                let got = prog.eval(&Env {
                    consts: &consts,
                    ..base
                });
                for ((&g, &e), &s) in got.iter().zip(&expected).zip(&scale) {
                    assert!(rel(e, g, s) < 1e-14, "{g} against {e}");
                }
            }
        }
        let total = |b: &Program, p: &Program| {
            let (x, y) = (b.op_count(), p.op_count());
            OpCount {
                add: x.add + y.add,
                mul: x.mul + y.mul,
                div: x.div + y.div,
                sqrt: x.sqrt + y.sqrt,
                trig: x.trig + y.trig,
                cmp: x.cmp + y.cmp,
            }
        };
        (total(&pb, &pp), total(&ob, &op))
    }
}

#[test]
fn sin_squared_plus_cos_squared_is_one() {
    let mut s = Scratch::new();
    let e = s.parse("m*k*sin(q1)^2*u1*q2 + m*k*cos(q1)^2*u1*q2 + u2");
    let (plain, opt) = s.check(&[e]);
    assert!(opt.total() < plain.total(), "{plain:?} → {opt:?}");
    // m*k (bind) and b.consts[0]*u1*q2 + u2: no trig call is left.
    assert_eq!(opt.trig, 0);
    assert_eq!((opt.add, opt.mul), (1, 3));
}

#[test]
fn squares_with_other_powers_and_hyperbolic_squares() {
    let mut s = Scratch::new();
    // sin³ + sin·cos² = sin; cosh² − sinh² = 1.
    let e = s.parse("k*sin(q1)^3*u1 + k*sin(q1)*cos(q1)^2*u1 + m*cosh(q2)^2 - m*sinh(q2)^2");
    // The hyperbolic squares cancel: what the arena computes is good to their size.
    let scale = s.parse("k + m*cosh(q2)^2");
    let (plain, opt) = s.check_scaled(&[e], &[scale]);
    assert!(opt.total() < plain.total(), "{plain:?} → {opt:?}");
    assert_eq!(opt.trig, 1);
}

#[test]
fn unequal_cofactors_are_left_alone() {
    let mut s = Scratch::new();
    let e = s.parse("m*sin(q1)^2*u1 + k*cos(q1)^2*u1");
    let (plain, opt) = s.check(&[e]);
    assert_eq!(opt, plain);
}

#[test]
fn a_constant_and_its_negation_are_stored_once() {
    let mut s = Scratch::new();
    // The coefficients go into the constants: 2*m*k and -2*m*k (and -2*c*m, a sum).
    let e = s.parse("2*m*k*q1 + u1 + (c - m)*u2");
    let f = s.parse("u2 - 2*m*k*q2");
    let g = s.parse("-2*m*k*q1*q2 + (m - c)*q1");
    let (pb, pp) = s.lower(&[e, f, g], true);
    let (ob, op) = s.lower(&[e, f, g], false);
    assert_eq!(pb.outputs.len(), 4, "the plain lowering stores each sign");
    assert_eq!(ob.outputs.len(), 2);
    assert!(ob.op_count().total() < pb.op_count().total());
    assert!(op.op_count().total() <= pp.op_count().total());
    s.check(&[e, f, g]);
}

#[test]
fn negative_terms_become_subtractions() {
    let mut s = Scratch::new();
    // -2.5*m*q1 is a term with a negative coefficient; -(u1 + q2) an output sum.
    let e = s.parse("u1 - 2.5*m*q1*u2");
    let f = s.parse("-(u1 + q2*u2)");
    let (_, p) = s.lower(&[e, f], false);
    for inst in &p.insts {
        match inst {
            super::Inst::Mul { coeff, .. } => assert!(*coeff > 0.0, "{inst:?}"),
            super::Inst::Add { plus, .. } => {
                for o in plus {
                    if let super::Operand::Temp(t) = o {
                        let neg =
                            matches!(&p.insts[*t], super::Inst::Mul { coeff, .. } if *coeff < 0.0);
                        assert!(!neg, "an added negation: {:?}", p.insts);
                    }
                }
            }
            _ => {}
        }
    }
    s.check(&[e, f]);
}

#[test]
fn shared_prefixes_of_sums_and_products_are_computed_once() {
    let mut s = Scratch::new();
    // Products: the factors of the state in the arena's order (creation order), so sin
    // and cos first, and the constant (of the parameters) last.
    let d = s.parse("m*sin(q1)*cos(q2)*u1");
    let e = s.parse("k*sin(q1)*cos(q2)*u1");
    let a = s.parse("k + u1*q1 + u2*q2 + q1*q2 + F");
    let b = s.parse("k + u1*q1 + u2*q2 + q1*q2 - u1");
    let c = s.parse("k + u1*q1 + u2*q2 + q1*q2");
    let (plain, opt) = s.check(&[a, b, c, d, e]);
    // Sums: 4 + 4 + 3 additions become 3 + 1 + 1; products: 3 + 3 become 2 + 1 + 1.
    assert_eq!(plain.add - opt.add, 6, "{plain:?} → {opt:?}");
    assert_eq!(plain.mul - opt.mul, 2, "{plain:?} → {opt:?}");
}

#[test]
fn powers_of_one_base_share_their_squares() {
    let mut s = Scratch::new();
    let e = s.parse("q1^2*u1 + q1^4*u2 + q1^3 + q2^4");
    let (plain, opt) = s.check(&[e]);
    // q1: 1 + 3 + 2 multiplications become 1 + 1 + 1; q2^4: 3 become 2.
    assert_eq!(plain.mul - opt.mul, 4, "{plain:?} → {opt:?}");
}

/// The outputs of each emitted function of a model, as `emit::module` forms them (the
/// derived symbols substituted).
fn model_outputs(m: &mut ModelSpec) -> Vec<(&'static str, Vec<Expr>)> {
    let eq = crate::kane::derive(m);
    let jac = crate::linearize::jacobians(m, &eq);
    let map: FxHashMap<_, _> = m.derived.iter().map(|d| (d.sym, d.def)).collect();
    let mut memo = FxHashMap::default();
    let a = &mut m.arena;
    let mut sub = |v: Vec<Expr>| -> Vec<Expr> {
        v.into_iter()
            .map(|e| a.substitute_memo(e, &map, &mut memo))
            .collect()
    };
    let mm: Vec<Expr> = eq.mass_matrix.iter().flatten().copied().collect();
    let mut dynamics = mm.clone();
    dynamics.extend_from_slice(&eq.forcing);
    let mut lin = jac.stiffness.clone();
    lin.extend_from_slice(&jac.damping);
    vec![
        ("mass_matrix", sub(mm)),
        ("forcing", sub(eq.forcing.clone())),
        ("dynamics", sub(dynamics)),
        ("kinetic_energy", sub(vec![eq.kinetic_energy])),
        ("potential_energy", sub(vec![eq.potential_energy])),
        (
            "point_positions",
            sub(eq.point_positions.iter().flatten().copied().collect()),
        ),
        (
            "point_velocities",
            sub(eq.point_velocities.iter().flatten().copied().collect()),
        ),
        (
            "point_accelerations",
            sub(eq.point_accelerations.iter().flatten().copied().collect()),
        ),
        (
            "body_rotations",
            sub(eq
                .body_rotations
                .iter()
                .flatten()
                .flatten()
                .copied()
                .collect()),
        ),
        (
            "body_angular_velocities",
            sub(eq
                .body_angular_velocities
                .iter()
                .flatten()
                .copied()
                .collect()),
        ),
        ("linearization", sub(lin)),
        ("input_matrix", sub(jac.input.clone())),
    ]
}

/// The shipped models' files.
fn model_files() -> Vec<std::path::PathBuf> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../models");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("models folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 6, "the shipped models");
    files
}

/// Every shipped model: the lowered programs (bind step, then each function) evaluate to
/// the values of the expressions they come from, at random states and parameters near
/// the defaults; and they never take more operations than the plain lowering's.
#[test]
fn lowered_models_equal_their_expressions() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    for path in model_files() {
        let name = path.file_stem().unwrap().to_str().unwrap().to_owned();
        let src = std::fs::read_to_string(&path).unwrap();
        let mut m = kanegen_frontend::model::load(&src, &format!("models/{name}.yaml")).unwrap();
        let groups = model_outputs(&mut m);
        let roots: Vec<Expr> = groups.iter().flat_map(|g| g.1.iter().copied()).collect();
        let lower = |m: &mut ModelSpec, plain: bool| {
            let mut low = if plain {
                Lowering::plain(&mut m.arena)
            } else {
                Lowering::new(&mut m.arena)
            };
            let progs: Vec<Program> = groups.iter().map(|g| low.program(&g.1)).collect();
            (low.bind_program(), progs)
        };
        let (plain_bind, plain) = lower(&mut m, true);
        let (bind, progs) = lower(&mut m, false);
        // The bind step may take a few more operations (parameter-only parts the passes
        // move out of the functions: the bicycle's bind, 62 → 71 additions), as long as
        // the model's operations in all do not grow.
        let total = |b: &Program, ps: &[Program]| {
            b.op_count().total() + ps.iter().map(|p| p.op_count().total()).sum::<usize>()
        };
        assert!(
            total(&bind, &progs) <= total(&plain_bind, &plain),
            "{name}: bind {:?} → {:?}",
            plain_bind.op_count(),
            bind.op_count()
        );
        for ((g, p), q) in groups.iter().zip(&progs).zip(&plain) {
            let (a, b) = (p.op_count(), q.op_count());
            let no_more = a.add <= b.add && a.mul <= b.mul && a.div <= b.div;
            assert!(
                no_more && a.sqrt <= b.sqrt && a.trig <= b.trig,
                "{name} {}: {b:?} → {a:?}",
                g.0
            );
        }
        let (n, nu) = (m.n_q(), m.n_u());
        for _ in 0..3 {
            let params: Vec<f64> = m
                .params
                .iter()
                .map(|p| p.default * rng.uniform(0.9, 1.1))
                .collect();
            let q: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let qd: Vec<f64> = (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let qdd: Vec<f64> = (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let u: Vec<f64> = (0..m.inputs.len())
                .map(|_| rng.uniform(-5.0, 5.0))
                .collect();
            let t = rng.uniform(0.0, 2.0);
            let mut symbols = vec![0.0; m.arena.n_symbols()];
            for (p, &v) in m.params.iter().zip(&params) {
                symbols[p.sym.index()] = v;
            }
            for (i, c) in m.coords.iter().enumerate() {
                symbols[c.q.index()] = q[i];
            }
            for (k, s) in m.speeds.iter().enumerate() {
                symbols[s.u.index()] = qd[k];
                symbols[s.a.index()] = qdd[k];
            }
            for (k, (_, s)) in m.inputs.iter().enumerate() {
                symbols[s.index()] = u[k];
            }
            symbols[m.time.index()] = t;
            m.fill_derived(&mut symbols);
            let mut ev = kanegen_frontend::symbolic::Evaluator::new(&m.arena, &symbols);
            let expected: Vec<f64> = roots.iter().map(|&e| ev.eval(e)).collect();
            let base = Env {
                params: &params,
                q: &q,
                qd: &qd,
                qdd: &qdd,
                u: &u,
                t,
                ..Env::default()
            };
            let consts = bind.eval(&base);
            let env = Env {
                consts: &consts,
                ..base
            };
            let mut at = 0;
            for ((g, _), p) in groups.iter().zip(&progs) {
                let got = p.eval(&env);
                let want = &expected[at..at + got.len()];
                at += got.len();
                let scale = want.iter().fold(0.0f64, |s, x| s.max(x.abs()));
                for (k, (&x, &y)) in got.iter().zip(want).enumerate() {
                    assert!(
                        rel(y, x, scale) < 1e-12,
                        "{name} {g}[{k}]: {x} against {y} (scale {scale})"
                    );
                }
            }
        }
    }
}

/// Without the square identities, the passes change no rounding: every shipped model's
/// programs give the plain lowering's values to the bit (the emitted code is held to its
/// earlier results at 1e-14, through ill-conditioned solves). With the reassociation of
/// shared subsets they would not.
#[test]
fn passes_keep_every_value_to_the_bit() {
    let mut rng = Rng(7);
    for path in model_files() {
        let name = path.file_stem().unwrap().to_str().unwrap().to_owned();
        let src = std::fs::read_to_string(&path).unwrap();
        let mut m = kanegen_frontend::model::load(&src, &format!("models/{name}.yaml")).unwrap();
        let groups = model_outputs(&mut m);
        let lower = |m: &mut ModelSpec, plain: bool| {
            let mut low = if plain {
                Lowering::plain(&mut m.arena)
            } else {
                Lowering::new(&mut m.arena)
            };
            low.squares = false;
            let progs: Vec<Program> = groups.iter().map(|g| low.program(&g.1)).collect();
            (low.bind_program(), progs)
        };
        let (pb, pp) = lower(&mut m, true);
        let (ob, op) = lower(&mut m, false);
        let (n, nu) = (m.n_q(), m.n_u());
        for _ in 0..3 {
            let params: Vec<f64> = m
                .params
                .iter()
                .map(|p| p.default * rng.uniform(0.9, 1.1))
                .collect();
            let q: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let qd: Vec<f64> = (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let qdd: Vec<f64> = (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let u: Vec<f64> = (0..m.inputs.len())
                .map(|_| rng.uniform(-5.0, 5.0))
                .collect();
            let base = Env {
                params: &params,
                q: &q,
                qd: &qd,
                qdd: &qdd,
                u: &u,
                t: rng.uniform(0.0, 2.0),
                ..Env::default()
            };
            let (pc, oc) = (pb.eval(&base), ob.eval(&base));
            for ((g, a), b) in groups.iter().zip(&pp).zip(&op) {
                let x = a.eval(&Env {
                    consts: &pc,
                    ..base
                });
                let y = b.eval(&Env {
                    consts: &oc,
                    ..base
                });
                for k in 0..x.len() {
                    // The sign of a zero may differ (a folded sign on a cancelled sum).
                    let same = x[k].to_bits() == y[k].to_bits() || (x[k] == 0.0 && y[k] == 0.0);
                    assert!(same, "{name} {}[{k}]: {} against {}", g.0, y[k], x[k]);
                }
            }
        }
    }
}

/// The piecewise functions lowered: the same values as the arena's, a comparison or
/// selection counted once (`clamp` twice), `atan2` and `ramp` as calls; negated arguments
/// keep their sign, and `abs` and `sign` take a negation out of their argument.
#[test]
fn piecewise_functions_are_lowered_and_counted() {
    let mut s = Scratch::new();
    let e = s.parse(
        "min(q1, m) + clamp(u1, -k, k)*sign(q2) + if(q1 < q2, abs(u1), ramp(q2, 0, m)) + atan2(q1, u2)",
    );
    let f = s
        .parse("max(-q1 - q2, u1) + if(-q1 >= k*u2, step(-q2), -u1) + sign(-u1 - q2)*abs(q2 - u1)");
    let (_, opt) = s.check(&[e]);
    assert_eq!((opt.cmp, opt.trig, opt.sqrt), (6, 2, 0), "{opt:?}");
    let (_, opt) = s.check(&[f]);
    assert_eq!(opt.cmp, 5, "{opt:?}");
    // Only the state-dependent parts are left: min(q1, m) reads the parameter.
    let (bind, p) = s.lower(&[e], false);
    assert!(bind.outputs.len() <= 2, "{:?}", bind.outputs);
    assert!(p.insts.iter().any(|i| matches!(i, super::Inst::Op(..))));
}

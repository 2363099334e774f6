//! The C export (`kanegen emit MODEL --lang c`): every shipped model's header and source
//! compile with the system C compiler under `-std=c99 -Wall -Wextra -Werror -pedantic`,
//! and a small driver's mass matrix, forcing and accelerations at seeded random states
//! agree with `kanegen eval --json` to 1e-12 (relative), its energies, point positions,
//! kinematics and normalization with the built-in Rust model. `--lang rust` writes the
//! generator's module.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use kanegen_models::{MODELS, Model};
use serde_json::Value;

use crate::support::{Rng, json_of, kanegen, rel_diff, stderr, tool};

/// Random states per model.
const STATES: usize = 3;

/// Largest relative difference allowed between the C and the Rust results.
const TOL: f64 = 1e-12;

/// The flags every export must compile with.
const FLAGS: &[&str] = &[
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
    "-O1",
];

/// One evaluation point: the coordinates as drawn (`raw`, for `normalize`) and as
/// normalized by the Rust model (where everything is evaluated).
struct State {
    t: f64,
    raw: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    u: Vec<f64>,
}

/// A scratch folder of this test process.
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kanegen-c-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Seeded random states at which the Rust model's `normalize` succeeds (closed loops
/// assemble from the coordinates drawn).
fn states(m: &dyn Model, seed: u64) -> Vec<State> {
    let b = m.bind(&m.default_parameters());
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    for _ in 0..100 * STATES {
        if out.len() == STATES {
            break;
        }
        let raw = rng.vec(m.coordinates().len(), -0.4, 0.4);
        let mut q = raw.clone();
        b.normalize(&mut q);
        let qd = rng.vec(m.speeds().len(), -1.0, 1.0);
        let u = rng.vec(m.inputs().len(), -1.0, 1.0);
        let t = rng.uniform(0.0, 2.0);
        if q.iter().all(|x| x.is_finite()) {
            out.push(State { t, raw, q, qd, u });
        }
    }
    assert_eq!(
        out.len(),
        STATES,
        "{}: no states where loops assemble",
        m.name()
    );
    out
}

/// `{a, b, c}` of `%.17g`-exact literals (`{0.0}` for none: C has no empty arrays).
fn c_array(v: &[f64]) -> String {
    if v.is_empty() {
        return "{0.0}".into();
    }
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("{{{}}}", items.join(", "))
}

/// The driver: binds the default parameters, then at each state prints `normalize` of
/// the raw coordinates, and at the normalized ones the mass matrix and forcing of
/// `dynamics`, `qdd`, both energies, the point positions and the kinematics, one tagged
/// line each, with `%.17g`.
fn driver(name: &str, m: &dyn Model, states: &[State]) -> String {
    let (nq, nu, np) = (m.coordinates().len(), m.speeds().len(), m.points().len());
    let one = |n: usize| n.max(1);
    let mut s = format!(
        "#include <stdio.h>
#include \"{name}.h\"

static void put(const char *tag, const double *v, int n) {{
    int i;
    printf(\"%s\", tag);
    for (i = 0; i < n; ++i) {{
        printf(\" %.17g\", v[i]);
    }}
    printf(\"\\n\");
}}

int main(void) {{
    {name}_params p = {name}_params_default();
    {name}_bound b;
    {name}_bind(&b, &p);
"
    );
    for st in states {
        s += &format!(
            "    {{
        const double t = {t:?};
        double raw[{nq1}] = {raw};
        const double q[{nq1}] = {q};
        const double qd[{nu1}] = {qd};
        const double u[{ni1}] = {u};
        double m[{nn}], f[{nu1}], a[{nu1}], pts[{np3}], kin[{nq1}];
        {name}_normalize(&b, raw);
        put(\"N\", raw, {nq});
        {name}_dynamics(&b, t, q, qd, u, m, f);
        put(\"M\", m, {nn0});
        put(\"F\", f, {nu});
        if ({name}_qdd(&b, t, q, qd, u, a) != 0) {{
            printf(\"not positive definite\\n\");
        }}
        put(\"A\", a, {nu});
        printf(\"E %.17g %.17g\\n\", {name}_kinetic_energy(&b, q, qd), {name}_potential_energy(&b, q));
        {name}_point_positions(&b, q, pts);
        put(\"P\", pts, {np3_0});
        {name}_kinematics(&b, q, qd, kin);
        put(\"K\", kin, {nq});
    }}
",
            t = st.t,
            raw = c_array(&st.raw),
            q = c_array(&st.q),
            qd = c_array(&st.qd),
            u = c_array(&st.u),
            nq1 = one(nq),
            nu1 = one(nu),
            ni1 = one(st.u.len()),
            nn = one(nu * nu),
            nn0 = nu * nu,
            np3 = one(3 * np),
            np3_0 = 3 * np,
        );
    }
    s + "    return 0;\n}\n"
}

/// Compiles `NAME.c` and `main.c` in `dir` into `dir/run` with `cc` and the flags; the
/// seconds the model's source took alone (`-c`).
fn compile(cc: &Path, dir: &Path, name: &str) -> f64 {
    let start = Instant::now();
    let obj = dir.join(format!("{name}.o"));
    let out = Command::new(cc)
        .args(FLAGS)
        .arg("-c")
        .arg(dir.join(format!("{name}.c")))
        .arg("-o")
        .arg(&obj)
        .output()
        .expect("the C compiler runs");
    let secs = start.elapsed().as_secs_f64();
    assert!(
        out.status.success(),
        "{name}.c does not compile with {FLAGS:?}:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new(cc)
        .args(FLAGS)
        .arg(dir.join("main.c"))
        .arg(&obj)
        .arg("-lm")
        .arg("-o")
        .arg(dir.join("run"))
        .output()
        .expect("the C compiler runs");
    assert!(
        out.status.success(),
        "the driver of {name} does not compile:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    secs
}

/// The driver's output: for each state, its tagged lines as `(tag, values)`.
fn run_driver(dir: &Path) -> Vec<Vec<(String, Vec<f64>)>> {
    let out = Command::new(dir.join("run"))
        .output()
        .expect("the driver runs");
    assert!(out.status.success(), "the driver fails");
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<(String, Vec<f64>)> = text
        .lines()
        .map(|l| {
            let mut w = l.split_whitespace();
            let tag = w.next().unwrap_or_default().to_owned();
            let v = w.map(|x| x.parse::<f64>().unwrap_or(f64::NAN)).collect();
            (tag, v)
        })
        .collect();
    lines.chunks(7).map(<[_]>::to_vec).collect()
}

/// The values of `tag` among a state's lines.
fn tagged<'a>(lines: &'a [(String, Vec<f64>)], tag: &str) -> &'a [f64] {
    &lines
        .iter()
        .find(|(t, _)| t == tag)
        .unwrap_or_else(|| panic!("no line {tag} in {lines:?}"))
        .1
}

/// What `kanegen eval --json` reports at a state: the mass matrix (row-major), the
/// forcing and `q̈`.
type Eval = (Vec<f64>, Vec<f64>, Vec<f64>);

/// `kanegen eval ARG --json` at each state; a state's coordinates become those eval reports
/// using (it normalizes them again: a quaternion can change in its last bit).
fn eval_all(arg: &str, m: &dyn Model, states: &mut [State]) -> Vec<Eval> {
    states.iter_mut().map(|st| eval_at(arg, m, st)).collect()
}

/// `kanegen eval ARG --json` at a state.
fn eval_at(arg: &str, m: &dyn Model, st: &mut State) -> Eval {
    let join = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let (t, q, qd) = (format!("{:?}", st.t), join(&st.q), join(&st.qd));
    let mut args = vec!["eval", arg, "--json", "--t", &t, "--q", &q, "--qd", &qd];
    let inputs: Vec<String> = (m.inputs().iter().zip(&st.u))
        .map(|(n, v)| format!("{n}={v:?}"))
        .collect();
    for i in &inputs {
        args.extend(["--input", i]);
    }
    let out = kanegen(&args);
    json_of(&out);
    // The numbers are read from the text with `str::parse` (serde_json's own parsing can
    // be an ulp off without its `float_roundtrip` feature).
    let text = String::from_utf8(out.stdout).unwrap();
    let nums = |key: &str| -> Vec<f64> {
        let at = text.find(&format!("\"{key}\":")).unwrap() + key.len() + 3;
        let mut depth = 0;
        let end = at
            + text[at..]
                .char_indices()
                .find(|&(_, c)| {
                    depth += match c {
                        '[' => 1,
                        ']' => -1,
                        _ => 0,
                    };
                    depth == 0
                })
                .unwrap()
                .0;
        text[at..end]
            .split(['[', ']', ','])
            .filter(|x| !x.trim().is_empty())
            .map(|x| x.trim().parse::<f64>().unwrap())
            .collect()
    };
    if text.contains("\"q\":") {
        st.q = nums("q");
    }
    (nums("mass_matrix"), nums("forcing"), nums("qdd"))
}

/// The largest relative difference between the driver's results and the Rust ones
/// (`kanegen eval` for `M`, `f`, `q̈`; the built-in model for the rest), over the states.
fn compare(m: &dyn Model, states: &[State], evals: &[Eval], c: &[Vec<(String, Vec<f64>)>]) -> f64 {
    let b = m.bind(&m.default_parameters());
    let mut worst = 0.0f64;
    let mut check = |what: &str, got: &[f64], want: &[f64]| {
        let d = if want.is_empty() && got.is_empty() {
            0.0
        } else if got.len() != want.len() {
            f64::INFINITY
        } else {
            rel_diff(got, want)
        };
        let d = if d.is_nan() { f64::INFINITY } else { d };
        if d > TOL {
            eprintln!(
                "{}: {what} differs by {d:e}: C {got:?}, Rust {want:?}",
                m.name()
            );
        }
        worst = worst.max(d);
    };
    for ((st, lines), (mm, f, a)) in states.iter().zip(c).zip(evals) {
        check("mass matrix", tagged(lines, "M"), mm);
        check("forcing", tagged(lines, "F"), f);
        check("qdd", tagged(lines, "A"), a);
        let mut q = st.raw.clone();
        b.normalize(&mut q);
        check("normalize", tagged(lines, "N"), &q);
        let energies = [b.kinetic_energy(&st.q, &st.qd), b.potential_energy(&st.q)];
        // Each energy on its own scale (the potential energy can be near zero).
        let e = tagged(lines, "E");
        check("kinetic energy", &e[..1], &energies[..1]);
        check("potential energy", &e[1..], &energies[1..]);
        let mut pts = vec![[0.0; 3]; m.points().len()];
        b.point_positions(&st.q, &mut pts);
        check("point positions", tagged(lines, "P"), pts.as_flattened());
        let mut kin = vec![0.0; st.q.len()];
        b.kinematics(&st.q, &st.qd, &mut kin);
        check("kinematics", tagged(lines, "K"), &kin);
    }
    worst
}

/// Exports model `name` into `dir` with the CLI (`kanegen emit NAME --lang c`).
fn export(name: &str, dir: &Path) {
    let out = kanegen(&["emit", name, "--lang", "c", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "emit {name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every shipped model, in parallel (as many at a time as there are processors): its
/// export compiles without a warning and agrees with the Rust model to 1e-12.
#[test]
fn every_model_compiles_and_agrees_with_eval() {
    let Some(cc) = tool("KANEGEN_CC", "cc") else {
        return;
    };
    let dir = scratch("all");
    let next = AtomicUsize::new(0);
    let split = AtomicUsize::new(0);
    let results: Mutex<Vec<(&str, f64, f64, usize)>> = Mutex::new(Vec::new());
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get().min(4));
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(m) = MODELS.get(i) else { break };
                    let d = dir.join(m.name());
                    std::fs::create_dir_all(&d).unwrap();
                    export(m.name(), &d);
                    let mut sts = states(*m, 7 + i as u64);
                    let evals = eval_all(m.name(), *m, &mut sts);
                    std::fs::write(d.join("main.c"), driver(m.name(), *m, &sts)).unwrap();
                    let secs = compile(&cc, &d, m.name());
                    let worst = compare(*m, &sts, &evals, &run_driver(&d));
                    let source = std::fs::read_to_string(d.join(format!("{}.c", m.name())));
                    let source = source.unwrap();
                    let size = source.len();
                    if source.contains("_part0(") {
                        split.fetch_add(1, Ordering::SeqCst);
                    }
                    results.lock().unwrap().push((m.name(), worst, secs, size));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by(|a, b| a.0.cmp(b.0));
    for (name, worst, secs, size) in &results {
        eprintln!(
            "{name:<26} max rel diff {worst:9.2e}  cc -O1 {secs:5.2} s  {:4} KiB",
            size / 1024
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(results.len(), MODELS.len());
    // The big models' functions are split into parts: that path is tested too.
    assert!(split.into_inner() > 0, "no export was split into parts");
    let bad: Vec<_> = results.iter().filter(|r| r.1 > TOL).collect();
    assert!(bad.is_empty(), "differ by more than {TOL:e}: {bad:?}");
}

/// The comparison can fail: a sign flipped in the exported forcing of the double
/// pendulum is caught.
#[test]
fn a_wrong_sign_in_the_export_is_caught() {
    let Some(cc) = tool("KANEGEN_CC", "cc") else {
        return;
    };
    let m = kanegen_models::find("double_pendulum").unwrap();
    let dir = scratch("sign");
    export(m.name(), &dir);
    let path = dir.join("double_pendulum.c");
    let src = std::fs::read_to_string(&path).unwrap();
    // The first `f[0] = ` of `dynamics` becomes its negation.
    let at = src.find("_dynamics(").unwrap();
    let k = at + src[at..].find("f[0] = ").unwrap() + "f[0] = ".len();
    let wrong = format!("{}-{}", &src[..k], &src[k..]);
    std::fs::write(&path, wrong).unwrap();
    let mut sts = states(m, 1);
    let evals = eval_all(m.name(), m, &mut sts);
    std::fs::write(dir.join("main.c"), driver(m.name(), m, &sts)).unwrap();
    compile(&cc, &dir, m.name());
    let worst = compare(m, &sts, &evals, &run_driver(&dir));
    std::fs::remove_dir_all(&dir).ok();
    assert!(worst > 1e-3, "a flipped sign went unnoticed: {worst:e}");
}

/// `--lang rust` writes the generator's module; `--json` names the files written; the
/// default language is Rust.
#[test]
fn rust_export_is_the_generators_module() {
    let dir = scratch("rust");
    let d = dir.to_str().unwrap();
    let m = kanegen_models::find("four_bar").unwrap();
    let doc = json_of(&kanegen(&["emit", "four_bar", "--out", d, "--json"]));
    assert_eq!(doc["lang"], "rust");
    let path = dir.join("four_bar.rs");
    assert_eq!(doc["files"], serde_json::json!([path.to_str().unwrap()]));
    let want = kanegen_derive::generate(m.source(), m.origin()).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), want);
    let doc = json_of(&kanegen(&[
        "emit", "four_bar", "--lang", "c", "--out", d, "--json",
    ]));
    assert_eq!(doc["lang"], "c");
    assert_eq!(doc["files"].as_array().unwrap().len(), 2);
    let c = kanegen_derive::generate_c(m.source(), m.origin()).unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.join("four_bar.h")).unwrap(),
        c.header
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("four_bar.c")).unwrap(),
        c.source
    );
    let text = kanegen(&["emit", "four_bar", "--lang", "c", "--out", d]);
    assert!(text.status.success());
    assert!(
        String::from_utf8_lossy(&text.stdout).starts_with("wrote "),
        "{text:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A model file that is not built in is exported too (and compiles); a file whose stem
/// cannot prefix C identifiers, a broken model, an unknown model and an unknown language
/// are refused with a message, under `--json` as one JSON object.
#[test]
fn model_files_and_refusals() {
    let dir = scratch("files");
    let d = dir.to_str().unwrap();
    let m = kanegen_models::find("double_pendulum").unwrap();
    // A description and units with what C comments and strings must not take as is.
    let text = m.source().replace("m1: 1.0", "m1: 1.5").replacen(
        "description: >",
        "description: >\n  Ends */ starts /* trigraph ??/",
        1,
    ) + "units: {tau1: \"N \\\" m °\"}\n";
    assert!(text.contains("m1: 1.5") && text.contains("??/"), "{text}");
    let file = dir.join("my_pendulum.yaml");
    std::fs::write(&file, &text).unwrap();
    let doc = json_of(&kanegen(&[
        "emit",
        file.to_str().unwrap(),
        "--lang",
        "c",
        "--out",
        d,
        "--json",
    ]));
    assert_eq!(doc["model"], "my_pendulum");
    let header = std::fs::read_to_string(dir.join("my_pendulum.h")).unwrap();
    assert!(
        header.contains("double m1; /* m1 (default 1.5) */"),
        "{header}"
    );
    if let Some(cc) = tool("KANEGEN_CC", "cc") {
        let out = Command::new(cc)
            .args(FLAGS)
            .arg("-c")
            .arg(dir.join("my_pendulum.c"))
            .arg("-o")
            .arg(dir.join("my_pendulum.o"))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // The header is C++ too (its `extern "C"` guard), where a C++ compiler runs.
    let cxx = Command::new("c++").arg("--version").output();
    if cxx.is_ok_and(|o| o.status.success()) {
        let out = Command::new("c++")
            .args(["-x", "c++", "-fsyntax-only", "-Wall", "-Wextra", "-Werror"])
            .arg(dir.join("my_pendulum.h"))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let bad_name = dir.join("2-link.yaml");
    std::fs::write(&bad_name, &text).unwrap();
    let err = stderr(&kanegen(&[
        "emit",
        bad_name.to_str().unwrap(),
        "--lang",
        "c",
        "--out",
        d,
    ]));
    assert!(err.contains("cannot prefix C identifiers"), "{err}");
    let out = kanegen(&[
        "emit",
        bad_name.to_str().unwrap(),
        "--lang",
        "c",
        "--out",
        d,
        "--json",
    ]);
    let e: Value = serde_json::from_str(stderr(&out).trim()).unwrap();
    assert!(
        e["error"].as_str().unwrap().contains("C identifiers"),
        "{e}"
    );
    let broken = dir.join("broken.yaml");
    std::fs::write(&broken, text.replace("mass: m1", "mass: -m1")).unwrap();
    let err = stderr(&kanegen(&[
        "emit",
        broken.to_str().unwrap(),
        "--lang",
        "c",
        "--out",
        d,
    ]));
    assert!(err.contains("broken.yaml"), "{err}");
    assert!(!dir.join("broken.c").exists());
    let err = stderr(&kanegen(&[
        "emit",
        "no_such_model",
        "--lang",
        "c",
        "--out",
        d,
    ]));
    assert!(err.contains("unknown model"), "{err}");
    let out = kanegen(&["emit", "double_pendulum", "--lang", "fortran", "--out", d]);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}

/// A model file that is not built in (the piecewise functions of the formula language in
/// its forces: `sign`, `step`, `ramp`, `clamp`, `min`, `max`, `if`, `atan2`): its export
/// agrees with `kanegen eval` of the file, which the generic solver serves (the same
/// equations, other roundings).
#[test]
fn a_model_file_agrees_with_the_generic_solver() {
    let Some(cc) = tool("KANEGEN_CC", "cc") else {
        return;
    };
    let dir = scratch("piecewise");
    let file = dir.join("piecewise.yaml");
    std::fs::write(&file, crate::piecewise::PIECEWISE).unwrap();
    let arg = file.to_str().unwrap();
    let m = kanegen::generic::Generic::load(crate::piecewise::PIECEWISE, arg).unwrap();
    export(arg, &dir);
    let mut sts = states(&m, 3);
    let evals = eval_all(arg, &m, &mut sts);
    std::fs::write(dir.join("main.c"), driver("piecewise", &m, &sts)).unwrap();
    compile(&cc, &dir, "piecewise");
    let worst = compare(&m, &sts, &evals, &run_driver(&dir));
    eprintln!("piecewise (a model file, the generic solver): max rel diff {worst:.2e}");
    std::fs::remove_dir_all(&dir).ok();
    assert!(worst <= TOL, "{worst:e}");
}

/// Functions split into parts (here of 3 named temporaries, so that every function of
/// two models is) compute the same bits: the split only passes values through `w`.
#[test]
fn functions_split_into_parts_agree() {
    let Some(cc) = tool("KANEGEN_CC", "cc") else {
        return;
    };
    for name in ["double_pendulum", "four_bar"] {
        let m = kanegen_models::find(name).unwrap();
        let dir = scratch(&format!("parts-{name}"));
        let c = kanegen_derive::generate_c_in_parts(m.source(), m.origin(), 3).unwrap();
        assert!(
            c.source.contains(&format!("{name}_dynamics_part1(")),
            "not split"
        );
        std::fs::write(dir.join(format!("{name}.h")), &c.header).unwrap();
        std::fs::write(dir.join(format!("{name}.c")), &c.source).unwrap();
        let mut sts = states(m, 5);
        let evals = eval_all(name, m, &mut sts);
        std::fs::write(dir.join("main.c"), driver(name, m, &sts)).unwrap();
        compile(&cc, &dir, name);
        let worst = compare(m, &sts, &evals, &run_driver(&dir));
        std::fs::remove_dir_all(&dir).ok();
        assert!(worst <= TOL, "{name}: {worst:e}");
    }
}

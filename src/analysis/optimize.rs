//! `kanegen optimize`: a scenario's parameters searched by particle swarm to minimize one
//! of its summary entries (e.g. the time after an impact until the deflection stays below
//! 0.01 m). The search settings come from the scenario's `optimize` section, and the
//! command line overrides them.

use serde_json::json;

use super::pso::{self, Settings};
use super::study::Study;
use crate::sim::report;
use crate::sim::run::Trajectory;

/// Options of `kanegen optimize`.
#[derive(Clone, Debug, Default)]
pub struct OptimizeArgs {
    /// Scenario path or stem.
    pub scenario: String,
    /// `NAME=LO..HI`, each searched parameter (replaces the section's list).
    pub params: Vec<String>,
    /// The summary entry minimized.
    pub objective: Option<String>,
    /// Swarm size.
    pub swarm: Option<usize>,
    /// Iterations after the initial swarm.
    pub iterations: Option<usize>,
    /// Random seed.
    pub seed: Option<u64>,
    /// Output folder.
    pub out: String,
    /// JSON output.
    pub json: bool,
    /// The solver of the scenario's model (`None`: generated code when built in).
    pub solver: Option<crate::source::Solver>,
}

/// Parses `NAME=LO..HI`.
pub fn parse_bound(text: &str) -> Result<(String, f64, f64), String> {
    let (name, range) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` is not NAME=LO..HI"))?;
    let (lo, hi) = super::commands::parse_range(range)?;
    Ok((name.trim().to_owned(), lo, hi))
}

/// Runs the search and writes `DIR/<stem>_optimize.csv` (the convergence history) and
/// `DIR/<stem>_optimize.svg` (its plot).
pub fn optimize_command(args: &OptimizeArgs) -> Result<String, String> {
    let (mut study, sc) = Study::open(&args.scenario, args.solver)?;
    let spec = sc.optimize.clone().unwrap_or_default();
    let bounds: Vec<(String, f64, f64)> = if args.params.is_empty() {
        spec.parameters.clone()
    } else {
        args.params
            .iter()
            .map(|p| parse_bound(p).map_err(|e| format!("--param: {e}")))
            .collect::<Result<_, _>>()?
    };
    if bounds.is_empty() {
        return Err(format!(
            "nothing to search: give --param NAME=LO..HI, or an `optimize` section with `parameters` in {}",
            study.origin
        ));
    }
    for (name, _, _) in &bounds {
        if !sc.model.parameters().contains(&name.as_str()) {
            return Err(format!(
                "`{name}` is not a parameter of model `{}`; parameters: {}",
                sc.model.name(),
                sc.model.parameters().join(", ")
            ));
        }
        if bounds.iter().filter(|b| b.0 == *name).count() > 1 {
            return Err(format!("`{name}` is searched twice"));
        }
    }
    let objective = args.objective.clone().or(spec.objective.clone()).ok_or(
        "no objective: give --objective SUMMARY_NAME or `objective` in the `optimize` section",
    )?;
    let objective = study.objective(&sc, &objective)?;
    let defaults = Settings::default();
    let settings = Settings {
        swarm: args.swarm.or(spec.swarm).unwrap_or(defaults.swarm),
        iterations: args
            .iterations
            .or(spec.iterations)
            .unwrap_or(defaults.iterations),
        seed: args.seed.or(spec.seed).unwrap_or(defaults.seed),
        ..defaults
    };
    if settings.swarm == 0 {
        return Err("--swarm must be at least 1".into());
    }
    let names: Vec<String> = bounds.iter().map(|b| b.0.clone()).collect();
    let overrides = |x: &[f64]| -> Vec<(String, f64)> {
        names.iter().cloned().zip(x.iter().copied()).collect()
    };
    // Fail early (with the file's message) if the bounds' centre does not even load.
    let centre: Vec<f64> = bounds.iter().map(|b| 0.5 * (b.1 + b.2)).collect();
    study.load(&overrides(&centre))?;

    let start = std::time::Instant::now();
    let total = settings.swarm * (settings.iterations + 1);
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} optimizing [{bar:40}] {pos}/{len} runs, {elapsed} ({eta} left)",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let box_: Vec<(f64, f64)> = bounds.iter().map(|b| (b.1, b.2)).collect();
    let outcome = pso::minimize(
        |x: &[f64]| study.run(&overrides(x), Some(&objective)).objective,
        &box_,
        &settings,
        &mut |done, _| bar.set_position(done as u64),
    );
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let best = study.run(&overrides(&outcome.best), Some(&objective));

    // History: CSV and convergence plot.
    let mut traj = Trajectory {
        names: vec!["best".into(), "mean".into()],
        ..Trajectory::default()
    };
    traj.names.extend(names.iter().cloned());
    for it in &outcome.history {
        traj.t.push(it.iteration as f64);
        let mut row = vec![it.best_value, it.mean_value];
        row.extend(&it.best);
        traj.rows.push(row);
    }
    std::fs::create_dir_all(&args.out).map_err(|e| format!("cannot create `{}`: {e}", args.out))?;
    let csv_path = format!("{}/{}_optimize.csv", args.out, sc.name);
    let svg_path = format!("{}/{}_optimize.svg", args.out, sc.name);
    let csv = report::csv_versus(&traj, "iteration");
    std::fs::write(&csv_path, csv).map_err(|e| format!("cannot write `{csv_path}`: {e}"))?;
    std::fs::write(
        &svg_path,
        report::svg_versus(
            &traj,
            &[0, 1],
            &format!("{}: {objective} (best and swarm mean)", sc.name),
            "iteration",
        ),
    )
    .map_err(|e| format!("cannot write `{svg_path}`: {e}"))?;

    let tuned_name = sc.tuned.map(|(i, _)| sc.model.parameters()[i]);
    if args.json {
        let values: serde_json::Map<String, serde_json::Value> = names
            .iter()
            .cloned()
            .zip(outcome.best.iter().map(|x| json!(x)))
            .collect();
        let summary: serde_json::Map<String, serde_json::Value> = best
            .summary
            .iter()
            .map(|v| (v.name.clone(), json!(v.value)))
            .collect();
        return Ok(format!(
            "{}\n",
            json!({
                "scenario": sc.name, "model": sc.model.name(), "solver": sc.model.solver(),
                "objective": objective, "best_value": outcome.best_value,
                "best": values, "tuned": tuned_name.map(|n| json!({ n: best.tuned })),
                "summary": summary, "evaluations": outcome.evaluations,
                "swarm": settings.swarm, "iterations": settings.iterations, "seed": settings.seed,
                "wall_seconds": wall, "history": csv_path, "plot": svg_path,
            })
        ));
    }
    let mut out = format!(
        "{} ({}, {} solver): minimized {objective} by particle swarm (swarm {}, {} iterations, seed {}): {} runs, {:.1} s wall\n",
        sc.name,
        sc.model.name(),
        sc.model.solver(),
        settings.swarm,
        settings.iterations,
        settings.seed,
        outcome.evaluations,
        wall
    );
    out += &format!(
        "  {:<12} {:>14} {:>14} {:>14}\n",
        "parameter", "optimum", "low", "high"
    );
    for (k, (name, lo, hi)) in bounds.iter().enumerate() {
        out += &format!("  {name:<12} {:>14.6} {lo:>14} {hi:>14}\n", outcome.best[k]);
    }
    if let (Some(n), Some(v)) = (tuned_name, best.tuned) {
        out += &format!("  {n:<12} {v:>14.6} (tuned)\n");
    }
    out += &format!("  {objective} = {}\n", outcome.best_value);
    if !best.summary.is_empty() {
        out += "summary at the optimum:\n";
        out += &report::summary_text(&best.summary);
    }
    out += &format!("wrote {csv_path} and {svg_path}\n");
    Ok(out)
}

//! The `kanegen` command line: `eval`, `derive`, `simulate`, `modes`, `tune`, `optimize`,
//! `sweep`, `list`.

use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use serde_json::json;

use crate::eval::{EvalRequest, evaluate, parse_assignment, parse_vector};
use crate::source::{Solver, resolve};

/// Kane's equations of multibody systems, from YAML to fast Rust.
#[derive(Parser, Debug)]
#[command(name = "kanegen", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum SolverArg {
    Generated,
    Generic,
}

impl SolverArg {
    fn solver(self) -> Solver {
        match self {
            SolverArg::Generated => Solver::Generated,
            SolverArg::Generic => Solver::Generic,
        }
    }
}

/// `--solver` of the commands that choose one when it is not given.
#[derive(clap::Args, Debug)]
struct SolverChoice {
    /// Which solver serves the model (default: the generated code for a built-in model,
    /// the generic solver for a model file that is not built in).
    #[arg(long, value_enum)]
    solver: Option<SolverArg>,
}

impl SolverChoice {
    fn get(&self) -> Option<Solver> {
        self.solver.map(SolverArg::solver)
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Format {
    Text,
    Latex,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum RootArg {
    Largest,
    Smallest,
}

/// The state, locks and values shared by `modes` and `tune`.
#[derive(clap::Args, Debug)]
struct SetupArgs {
    /// State: NAME=VALUE of coordinates and rates (NAME_d), comma-separated (others 0).
    #[arg(long, value_name = "STATE", allow_hyphen_values = true)]
    at: Vec<String>,
    /// Coordinates held fixed, comma-separated, or `none` (default: those without stiffness).
    #[arg(long, value_name = "COORDS")]
    lock: Option<String>,
    /// Parameter override NAME=VALUE (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    set: Vec<String>,
    /// Input value NAME=VALUE (repeatable; unset inputs are zero).
    #[arg(long = "input", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    input: Vec<String>,
    /// Time.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    t: f64,
    #[command(flatten)]
    solver: SolverChoice,
}

impl SetupArgs {
    fn setup(self) -> crate::analysis::commands::Setup {
        crate::analysis::commands::Setup {
            solver: self.solver.get(),
            at: self.at,
            lock: self.lock,
            set: self.set,
            inputs: self.input,
            t: self.t,
        }
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Mass matrix, forcing and accelerations at one state, as JSON.
    Eval {
        /// Model name (see `kanegen list`) or path of a model YAML file.
        model: String,
        /// Time.
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        t: f64,
        /// Coordinates, comma-separated, in model order (default: zeros).
        #[arg(long, default_value = "", allow_hyphen_values = true)]
        q: String,
        /// Coordinate rates, comma-separated (default: zeros).
        #[arg(long, default_value = "", allow_hyphen_values = true)]
        qd: String,
        /// Parameter override NAME=VALUE (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
        set: Vec<String>,
        /// Input value NAME=VALUE (repeatable; unset inputs are zero).
        #[arg(long = "input", value_name = "NAME=VALUE", allow_hyphen_values = true)]
        input: Vec<String>,
        /// Which solver evaluates the model.
        #[arg(long, value_enum, default_value = "generated")]
        solver: SolverArg,
    },
    /// Print the derived equations: each Kane coefficient w_ij and forcing term.
    Derive {
        /// Model name or path of a model YAML file.
        model: String,
        /// Output format.
        #[arg(long, value_enum, default_value = "text")]
        format: Format,
        /// Print the operation counts of each emitted function instead.
        #[arg(long)]
        stats: bool,
        /// Truncate in these small coordinates (and their rates), comma-separated.
        #[arg(long, value_name = "COORDS")]
        small: Option<String>,
        /// Highest order kept in the small quantities (with --small).
        #[arg(long, default_value_t = 1)]
        order: u32,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Run a scenario: writes DIR/<stem>.csv and DIR/<stem>.svg, prints the summary.
    Simulate {
        /// Scenario file (or the stem of one in scenarios/).
        scenario: String,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        solver: SolverChoice,
    },
    /// Linearize about a state: M, C, K, natural frequencies, damping ratios, mode shapes.
    Modes {
        /// Model name or path of a model YAML file.
        model: String,
        #[command(flatten)]
        setup: SetupArgs,
        /// Print the matrices M, C, K and B also for systems of more than 4 free coordinates.
        #[arg(long)]
        matrices: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Find the parameter value that puts two natural frequencies in a ratio (internal resonance).
    Tune {
        /// Model name or path of a model YAML file.
        model: String,
        /// The ratio p:q of the two frequencies (w_i : w_j), e.g. 1:2 for w2 = 2 w1.
        #[arg(long)]
        ratio: String,
        /// The parameter to tune.
        #[arg(long)]
        param: String,
        /// Which two frequencies, 1-based in ascending order (default 1,2).
        #[arg(long)]
        pair: Option<String>,
        /// Allowed range LO..HI of the parameter (default: 1/1000 to 1000 times its value).
        #[arg(long, allow_hyphen_values = true)]
        range: Option<String>,
        /// Which value when several achieve the ratio.
        #[arg(long, value_enum, default_value = "largest")]
        root: RootArg,
        #[command(flatten)]
        setup: SetupArgs,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Search a scenario's parameters by particle swarm to minimize one of its summary entries.
    Optimize {
        /// Scenario file (or the stem of one in scenarios/).
        scenario: String,
        /// A searched parameter NAME=LO..HI (repeatable; default: the scenario's `optimize` section).
        #[arg(long = "param", value_name = "NAME=LO..HI", allow_hyphen_values = true)]
        params: Vec<String>,
        /// What to minimize: a summary entry's name, or MEASURE:OUTPUT[:VALUE][@FROM] such as settling:u1:0.01@10 (default: the section's `objective`).
        #[arg(long)]
        objective: Option<String>,
        /// Particles in the swarm (default: the section's, else 20).
        #[arg(long)]
        swarm: Option<usize>,
        /// Iterations after the initial swarm (default: the section's, else 30).
        #[arg(long)]
        iterations: Option<usize>,
        /// Random seed (default: the section's, else 1).
        #[arg(long)]
        seed: Option<u64>,
        /// Output folder (convergence history CSV and plot).
        #[arg(long, default_value = "out")]
        out: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        solver: SolverChoice,
    },
    /// Run a scenario over a grid of parameter values, in parallel: one CSV row per run.
    Sweep {
        /// Scenario file (or the stem of one in scenarios/).
        scenario: String,
        /// A swept parameter NAME=LO..HI:N (N values, ends included) or NAME=VALUE (repeatable).
        #[arg(
            long = "param",
            value_name = "NAME=LO..HI:N",
            allow_hyphen_values = true
        )]
        params: Vec<String>,
        /// Run only the K-th of N equal parts of the grid (e.g. a job array's task).
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: String,
        /// Output file (default DIR/<stem>_sweep.csv, or DIR/<stem>_sweep_K_of_N.csv).
        #[arg(long)]
        file: Option<String>,
        #[command(flatten)]
        solver: SolverChoice,
    },
    /// Join the shard files of one sweep into one file, checking that every run is there once.
    Merge {
        /// The shard files.
        files: Vec<String>,
        /// The merged file.
        #[arg(long)]
        out: String,
    },
    /// List the built-in models with their coordinates, parameters and inputs.
    List {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// Runs the program with the given arguments; errors go to stderr.
pub fn run(cli: Cli) -> ExitCode {
    match dispatch(cli) {
        Ok(out) => {
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{}", e.trim_end());
            ExitCode::FAILURE
        }
    }
}

fn dispatch(cli: Cli) -> Result<String, String> {
    match cli.command {
        Command::Eval {
            model,
            t,
            q,
            qd,
            set,
            input,
            solver,
        } => {
            let req = EvalRequest {
                model,
                t,
                q: parse_vector(&q).map_err(|e| format!("--q: {e}"))?,
                qd: parse_vector(&qd).map_err(|e| format!("--qd: {e}"))?,
                set: set
                    .iter()
                    .map(|s| parse_assignment(s))
                    .collect::<Result<_, _>>()
                    .map_err(|e| format!("--set: {e}"))?,
                inputs: input
                    .iter()
                    .map(|s| parse_assignment(s))
                    .collect::<Result<_, _>>()
                    .map_err(|e| format!("--input: {e}"))?,
                solver: solver.solver(),
            };
            let v = evaluate(&req)?;
            Ok(format!("{v}\n"))
        }
        Command::Derive {
            model,
            format,
            stats,
            small,
            order,
            json,
        } => {
            let format = match format {
                Format::Text => kanegen_derive::text::Format::Text,
                Format::Latex => kanegen_derive::text::Format::Latex,
            };
            let source = resolve(&model)?;
            let (text, origin) = (source.text(), source.origin());
            if stats {
                let (_, st) =
                    kanegen_derive::generate_with_stats(text, origin).map_err(|e| e.to_string())?;
                if json {
                    let fns: serde_json::Map<String, serde_json::Value> = st
                        .functions
                        .iter()
                        .map(|(n, c)| {
                            (n.clone(), json!({"add": c.add, "mul": c.mul, "div": c.div, "sqrt": c.sqrt, "trig": c.trig, "total": c.total()}))
                        })
                        .collect();
                    return Ok(format!("{}\n", json!({ "model": model, "functions": fns })));
                }
                let mut out =
                    format!("operation counts of the emitted functions of {origin} (after CSE)\n");
                out += &format!(
                    "{:<18} {:>7} {:>7} {:>5} {:>5} {:>5} {:>7}\n",
                    "function", "add", "mul", "div", "sqrt", "trig", "total"
                );
                for (n, c) in &st.functions {
                    out += &format!(
                        "{n:<18} {:>7} {:>7} {:>5} {:>5} {:>5} {:>7}\n",
                        c.add,
                        c.mul,
                        c.div,
                        c.sqrt,
                        c.trig,
                        c.total()
                    );
                }
                return Ok(out);
            }
            if small.is_none() && order != 1 {
                return Err(
                    "--order applies to a truncation: give the small coordinates with --small"
                        .into(),
                );
            }
            if json && (small.is_some() || matches!(format, kanegen_derive::text::Format::Latex)) {
                return Err("--json prints the exact equations as text; it does not combine with --small or --format latex".into());
            }
            let mut m = kanegen_frontend::model::load(text, origin).map_err(|e| e.to_string())?;
            let eq = kanegen_derive::kane::derive(&mut m);
            if json {
                let lines = kanegen_derive::text::coefficient_lines(&mut m, &eq);
                let obj: serde_json::Map<String, serde_json::Value> = lines
                    .iter()
                    .map(|l| (l.label.clone(), json!(m.arena.display(l.expr).to_string())))
                    .collect();
                return Ok(format!(
                    "{}\n",
                    json!({ "model": m.name, "coordinates": m.coords.iter().map(|c| c.name.clone()).collect::<Vec<_>>(), "equations": obj })
                ));
            }
            if let Some(small) = small {
                let mut idx = Vec::new();
                for name in small.split(',').map(str::trim).filter(|n| !n.is_empty()) {
                    match m.coords.iter().position(|c| c.name == name) {
                        Some(i) => idx.push(i),
                        None => {
                            let names: Vec<&str> =
                                m.coords.iter().map(|c| c.name.as_str()).collect();
                            return Err(format!(
                                "--small: unknown coordinate `{name}`; coordinates: {}",
                                names.join(", ")
                            ));
                        }
                    }
                }
                return Ok(kanegen_derive::text::truncated_text(
                    &mut m, &eq, &idx, order, format,
                ));
            }
            Ok(kanegen_derive::text::equations(&mut m, &eq, format))
        }
        Command::Simulate {
            scenario,
            out,
            json,
            solver,
        } => simulate(&scenario, &out, json, solver.get()),
        Command::Modes {
            model,
            setup,
            matrices,
            json,
        } => crate::analysis::commands::modes_command(&model, &setup.setup(), matrices, json),
        Command::Tune {
            model,
            ratio,
            param,
            pair,
            range,
            root,
            setup,
            json,
        } => {
            let args = crate::analysis::commands::TuneArgs {
                param,
                ratio,
                pair,
                range,
                root: match root {
                    RootArg::Largest => crate::analysis::tune::Root::Largest,
                    RootArg::Smallest => crate::analysis::tune::Root::Smallest,
                },
            };
            crate::analysis::commands::tune_command(&model, &setup.setup(), &args, json)
        }
        Command::Optimize {
            scenario,
            params,
            objective,
            swarm,
            iterations,
            seed,
            out,
            json,
            solver,
        } => {
            crate::analysis::optimize::optimize_command(&crate::analysis::optimize::OptimizeArgs {
                scenario,
                params,
                objective,
                swarm,
                iterations,
                seed,
                out,
                json,
                solver: solver.get(),
            })
        }
        Command::Sweep {
            scenario,
            params,
            shard,
            out,
            file,
            solver,
        } => crate::analysis::sweep::sweep_command(&crate::analysis::sweep::SweepArgs {
            scenario,
            params,
            shard,
            out,
            file,
            solver: solver.get(),
        }),
        Command::Merge { files, out } => crate::analysis::sweep::merge_command(&files, &out),
        Command::List { json } => {
            let models = kanegen_models::MODELS;
            if json {
                let list: Vec<serde_json::Value> = models
                    .iter()
                    .map(|m| {
                        let params: serde_json::Map<String, serde_json::Value> =
                            m.parameters().iter().zip(m.default_parameters()).map(|(n, v)| ((*n).to_owned(), json!(v))).collect();
                        json!({
                            "name": m.name(), "origin": m.origin(), "description": m.description(),
                            "coordinates": m.coordinates(), "parameters": params, "inputs": m.inputs(), "points": m.points(),
                        })
                    })
                    .collect();
                return Ok(format!("{}\n", json!({ "models": list })));
            }
            let mut out = String::new();
            for m in models {
                out += &format!(
                    "{} ({}, {} coordinates)\n",
                    m.name(),
                    m.origin(),
                    m.coordinates().len()
                );
                if let Some(first) = m.description().lines().next() {
                    out += &format!("  {first}\n");
                }
                out += &format!("  coordinates: {}\n", m.coordinates().join(", "));
                let params: Vec<String> = m
                    .parameters()
                    .iter()
                    .zip(m.default_parameters())
                    .map(|(n, v)| format!("{n}={v}"))
                    .collect();
                out += &format!(
                    "  parameters:  {}\n",
                    if params.is_empty() {
                        "(none)".into()
                    } else {
                        params.join(", ")
                    }
                );
                out += &format!(
                    "  inputs:      {}\n",
                    if m.inputs().is_empty() {
                        "(none)".into()
                    } else {
                        m.inputs().join(", ")
                    }
                );
                if !m.points().is_empty() {
                    out += &format!("  points:      {}\n", m.points().join(", "));
                }
            }
            Ok(out)
        }
    }
}

fn simulate(arg: &str, out: &str, json: bool, solver: Option<Solver>) -> Result<String, String> {
    use crate::sim::{report, run};
    let (_, sc) = crate::analysis::study::Study::open(arg, solver)?;
    let start = std::time::Instant::now();
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} simulating [{bar:40}] t = {msg} s")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let duration = sc.duration;
    let traj = run::run(&sc, &mut |t| {
        if start.elapsed().as_millis() > 300 {
            bar.set_position((t / duration * 1000.0) as u64);
            bar.set_message(format!("{t:.2}"));
        }
    });
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let summary = run::summarize(&sc, &traj);
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create `{out}`: {e}"))?;
    let csv_path = format!("{out}/{}.csv", sc.name);
    let svg_path = format!("{out}/{}.svg", sc.name);
    std::fs::write(&csv_path, report::csv(&traj))
        .map_err(|e| format!("cannot write `{csv_path}`: {e}"))?;
    std::fs::write(
        &svg_path,
        report::svg(
            &traj,
            &sc.plot,
            &format!("{} ({})", sc.name, sc.model.name()),
        ),
    )
    .map_err(|e| format!("cannot write `{svg_path}`: {e}"))?;
    let text = if json {
        let values: serde_json::Map<String, serde_json::Value> = summary
            .iter()
            .map(|v| (v.name.clone(), json!({"value": v.value, "at": v.at})))
            .collect();
        format!(
            "{}\n",
            json!({
                "scenario": sc.name, "model": sc.model.name(), "solver": sc.model.solver(), "csv": csv_path, "plot": svg_path,
                "samples": traj.t.len(), "steps": traj.counts.accepted, "rejected": traj.counts.rejected,
                "evaluations": traj.counts.evaluations, "wall_seconds": wall, "error": traj.error, "summary": values,
            })
        )
    } else {
        let mut s = String::new();
        if let Some((i, v)) = sc.tuned {
            s += &format!("{} tuned to {v}\n", sc.model.parameters()[i]);
        }
        s += &format!(
            "{} ({}, {} solver): {} samples, {} steps ({} rejected), {:.3} s wall\n",
            sc.name,
            sc.model.name(),
            sc.model.solver(),
            traj.t.len(),
            traj.counts.accepted,
            traj.counts.rejected,
            wall
        );
        if !summary.is_empty() {
            s += "summary:\n";
            s += &report::summary_text(&summary);
        }
        s += &format!("wrote {csv_path} and {svg_path}\n");
        s
    };
    match &traj.error {
        // Everything computed up to the failure is written; the run still fails.
        Some(e) => Err(format!("{text}error: the run stopped at {e}")),
        None => Ok(text),
    }
}

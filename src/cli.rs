//! The `kanegen` command line: `eval`, `derive`, `simulate`, `modes`, `tune`, `optimize`,
//! `sweep`, `merge`, `list`, `emit`.
//!
//! Conventions shared by every command: each takes `--json` (its report as one JSON object
//! on stdout), and under `--json` an error is one JSON object on stderr,
//! `{"error": "..."}`, with the exit status it has without `--json` (1 for a command that
//! fails, 2 for a command line clap refuses).

use std::process::ExitCode;

use clap::builder::{EnumValueParser, PossibleValue};
use clap::{Arg, ArgAction, ArgMatches, ValueEnum, value_parser};
use serde_json::json;

use crate::eval::{EvalRequest, evaluate, parse_assignment, parse_vector};
use crate::source::{Solver, resolve};

/// The parsed command line: one subcommand and its arguments.
///
/// Built with clap's builder API (no derive macros, so no proc-macro dependencies):
/// [`parse_args`] parses the program's arguments, [`Cli::try_parse_from`] any list of them.
#[derive(Debug)]
pub struct Cli {
    command: Command,
}

/// Parses the program's arguments; on an error, or for `--help` and `--version`, prints
/// the message and exits (code 2 for a usage error, as clap does). With `--json` among the
/// arguments a usage error is printed as `{"error": "..."}`.
pub fn parse_args() -> Cli {
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    match cli_command().try_get_matches_from(&args) {
        Ok(m) => Cli::from_matches(&m),
        Err(e) => {
            use clap::error::ErrorKind;
            let shown = matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            );
            if !shown && args.iter().skip(1).any(|a| a == "--json") {
                let text = e.render().to_string();
                eprintln!("{}", json!({ "error": text.trim_end() }));
                std::process::exit(e.exit_code());
            }
            e.exit()
        }
    }
}

impl Cli {
    /// Parses `args` (the first is the program name).
    pub fn try_parse_from<I, T>(args: I) -> Result<Cli, clap::Error>
    where
        I: IntoIterator<Item = T>,
        T: Into<std::ffi::OsString> + Clone,
    {
        Ok(Cli::from_matches(
            &cli_command().try_get_matches_from(args)?,
        ))
    }

    /// Fills the typed arguments from clap's matches (of [`cli_command`]).
    fn from_matches(m: &ArgMatches) -> Cli {
        let command = match m.subcommand() {
            Some(("eval", m)) => Command::Eval {
                model: string(m, "model"),
                t: one(m, "t"),
                q: string(m, "q"),
                qd: string(m, "qd"),
                set: strings(m, "set"),
                input: strings(m, "input"),
                solver: SolverChoice::from_matches(m),
                json: m.get_flag("json"),
            },
            Some(("derive", m)) => Command::Derive {
                model: string(m, "model"),
                format: one(m, "format"),
                stats: m.get_flag("stats"),
                partials: m.get_flag("partials"),
                small: optional(m, "small"),
                order: one(m, "order"),
                json: m.get_flag("json"),
            },
            Some(("simulate", m)) => Command::Simulate {
                scenario: string(m, "scenario"),
                out: string(m, "out"),
                json: m.get_flag("json"),
                solver: SolverChoice::from_matches(m),
                view: m.get_flag("view").then(|| crate::view::ViewOptions {
                    beams: optional(m, "exaggerate"),
                    absorbers: optional(m, "exaggerate"),
                    max_frames: one(m, "frames"),
                }),
            },
            Some(("modes", m)) => Command::Modes {
                model: string(m, "model"),
                setup: SetupArgs::from_matches(m),
                matrices: m.get_flag("matrices"),
                json: m.get_flag("json"),
            },
            Some(("tune", m)) => Command::Tune {
                model: string(m, "model"),
                ratio: optional(m, "ratio"),
                frequency: optional(m, "frequency"),
                mode: optional(m, "mode"),
                param: string(m, "param"),
                pair: optional(m, "pair"),
                range: optional(m, "range"),
                root: one(m, "root"),
                setup: SetupArgs::from_matches(m),
                json: m.get_flag("json"),
            },
            Some(("optimize", m)) => Command::Optimize {
                scenario: string(m, "scenario"),
                params: strings(m, "param"),
                objective: optional(m, "objective"),
                swarm: optional(m, "swarm"),
                iterations: optional(m, "iterations"),
                seed: optional(m, "seed"),
                out: string(m, "out"),
                json: m.get_flag("json"),
                solver: SolverChoice::from_matches(m),
            },
            Some(("sweep", m)) => Command::Sweep {
                scenario: string(m, "scenario"),
                params: strings(m, "param"),
                shard: optional(m, "shard"),
                out: string(m, "out"),
                file: optional(m, "file"),
                solver: SolverChoice::from_matches(m),
                json: m.get_flag("json"),
            },
            Some(("merge", m)) => Command::Merge {
                files: strings(m, "files"),
                out: string(m, "out"),
                json: m.get_flag("json"),
            },
            Some(("list", m)) => Command::List {
                json: m.get_flag("json"),
            },
            Some(("emit", m)) => Command::Emit {
                model: string(m, "model"),
                lang: one(m, "lang"),
                out: string(m, "out"),
                json: m.get_flag("json"),
            },
            // `subcommand_required` lets no other case through.
            other => unreachable!("unknown subcommand {other:?}"),
        };
        Cli { command }
    }
}

/// The value of a required argument, or of one with a default.
fn one<T: Clone + Send + Sync + 'static>(m: &ArgMatches, id: &str) -> T {
    m.get_one::<T>(id)
        .cloned()
        .unwrap_or_else(|| unreachable!("`{id}` is required or has a default"))
}

fn string(m: &ArgMatches, id: &str) -> String {
    one(m, id)
}

fn optional<T: Clone + Send + Sync + 'static>(m: &ArgMatches, id: &str) -> Option<T> {
    m.get_one::<T>(id).cloned()
}

/// All values of a repeatable argument (none when not given).
fn strings(m: &ArgMatches, id: &str) -> Vec<String> {
    m.get_many::<String>(id)
        .map(|v| v.cloned().collect())
        .unwrap_or_default()
}

/// The whole command line: the program and its subcommands.
pub fn cli_command() -> clap::Command {
    clap::Command::new("kanegen")
        .version(env!("CARGO_PKG_VERSION"))
        .about(env!("CARGO_PKG_DESCRIPTION"))
        .subcommand_required(true)
        .arg_required_else_help(true)
        .subcommands([
            eval_command(),
            derive_command(),
            simulate_command(),
            modes_command(),
            tune_command(),
            optimize_command(),
            sweep_command(),
            merge_command(),
            list_command(),
            emit_command(),
        ])
}

/// A required positional argument.
fn positional(id: &'static str, value_name: &'static str, help: &'static str) -> Arg {
    Arg::new(id)
        .value_name(value_name)
        .required(true)
        .help(help)
}

/// An option `--ID <VALUE_NAME>` taking one value (a string unless a parser is set), given
/// at most once.
fn option(id: &'static str, value_name: &'static str, help: &'static str) -> Arg {
    Arg::new(id).long(id).value_name(value_name).help(help)
}

/// An option `--ID <VALUE_NAME>` that may be repeated; its values are collected.
fn repeated(id: &'static str, value_name: &'static str, help: &'static str) -> Arg {
    option(id, value_name, help).action(ArgAction::Append)
}

/// A flag `--ID`.
fn flag(id: &'static str, help: &'static str) -> Arg {
    Arg::new(id).long(id).action(ArgAction::SetTrue).help(help)
}

fn json_flag() -> Arg {
    flag(
        "json",
        "Print the report as one JSON object (and an error as {\"error\": ...} on stderr)",
    )
}

fn time_option() -> Arg {
    option("t", "T", "Time")
        .value_parser(value_parser!(f64))
        .default_value("0")
        .allow_hyphen_values(true)
}

fn set_option() -> Arg {
    repeated(
        "set",
        "NAME=VALUE",
        "Parameter override NAME=VALUE (repeatable)",
    )
    .allow_hyphen_values(true)
}

fn input_option() -> Arg {
    repeated(
        "input",
        "NAME=VALUE",
        "Input value NAME=VALUE (repeatable; unset inputs are zero)",
    )
    .allow_hyphen_values(true)
}

fn out_option(help: &'static str) -> Arg {
    option("out", "OUT", help).default_value("out")
}

const MODEL_HELP: &str = "Model name or path of a model YAML file";
const SCENARIO_HELP: &str = "Scenario file (or the stem of one in scenarios/)";

fn eval_command() -> clap::Command {
    clap::Command::new("eval")
        .about("Mass matrix, forcing and accelerations at one state, as JSON")
        .args([
            positional(
                "model",
                "MODEL",
                "Model name (see `kanegen list`) or path of a model YAML file",
            ),
            time_option(),
            option(
                "q",
                "Q",
                "Coordinates, comma-separated, in model order (default: zeros)",
            )
            .default_value("")
            .allow_hyphen_values(true),
            option(
                "qd",
                "QD",
                "Coordinate rates, comma-separated (default: zeros)",
            )
            .default_value("")
            .allow_hyphen_values(true),
            set_option(),
            input_option(),
            SolverChoice::arg(),
            flag(
                "json",
                "The report is JSON already; with --json an error is {\"error\": ...} on stderr too",
            ),
        ])
}

fn derive_command() -> clap::Command {
    clap::Command::new("derive")
        .about("Print the derived equations: each Kane coefficient w_ij and forcing term")
        .args([
            positional("model", "MODEL", MODEL_HELP),
            option("format", "FORMAT", "Output format")
                .value_parser(EnumValueParser::<Format>::new())
                .default_value("text"),
            flag(
                "stats",
                "Print the operation counts of each emitted function instead",
            ),
            flag(
                "partials",
                "Print the tables of partial angular velocities and partial velocities of every body and named point instead",
            ),
            option(
                "small",
                "COORDS",
                "Truncate in these small coordinates (and their rates), comma-separated",
            ),
            option(
                "order",
                "ORDER",
                "Highest order kept in the small quantities (with --small)",
            )
            .value_parser(value_parser!(u32))
            .default_value("1"),
            json_flag(),
        ])
}

fn simulate_command() -> clap::Command {
    clap::Command::new("simulate")
        .about("Run a scenario: writes DIR/<stem>.csv and DIR/<stem>.svg, prints the summary")
        .args([
            positional("scenario", "SCENARIO", SCENARIO_HELP),
            out_option("Output folder"),
            flag(
                "view",
                "Also write DIR/<stem>.html: an animated 3-D view of the run (one self-contained page)",
            ),
            option(
                "exaggerate",
                "FACTOR",
                "With --view: draw beam deflections and absorber strokes this many times larger (default: chosen so they show)",
            )
            .value_parser(value_parser!(f64))
            .allow_hyphen_values(true)
            .requires("view"),
            option(
                "frames",
                "N",
                "With --view: show at most N samples (every k-th sample and the last)",
            )
            .value_parser(value_parser!(usize))
            .default_value("5000"),
            json_flag(),
        ])
        .arg(SolverChoice::arg())
}

fn modes_command() -> clap::Command {
    clap::Command::new("modes")
        .about("Linearize about a state: M, C, K, natural frequencies, damping ratios, mode shapes")
        .arg(positional("model", "MODEL", MODEL_HELP))
        .args(SetupArgs::args())
        .args([
            flag(
                "matrices",
                "Print the matrices M, C, K and B also for systems of more than 4 free coordinates",
            ),
            json_flag(),
        ])
}

fn tune_command() -> clap::Command {
    clap::Command::new("tune")
        .about(
            "Find the parameter value that puts two natural frequencies in a ratio (internal resonance)",
        )
        .args([
            positional("model", "MODEL", MODEL_HELP),
            option(
                "ratio", "RATIO",
                "The ratio p:q of the two frequencies (w_i : w_j), e.g. 1:2 for w2 = 2 w1",
            ),
            option(
                "frequency", "HZ",
                "Instead of a ratio: the natural frequency (in Hz) that the mode chosen by --mode must have",
            )
            .value_parser(value_parser!(f64)),
            option("param", "PARAM", "The parameter to tune").required(true),
            option(
                "pair", "PAIR",
                "Which two frequencies, 1-based in ascending order (default 1,2); with --ratio",
            )
            .conflicts_with("frequency"),
            option(
                "mode", "MODE",
                "Which frequency --frequency sets, 1-based in ascending order (default 1)",
            )
            .value_parser(value_parser!(usize))
            .conflicts_with("ratio"),
            option(
                "range", "RANGE",
                "Allowed range LO..HI of the parameter (default: 1/1000 to 1000 times its value)",
            )
            .allow_hyphen_values(true),
            option("root", "ROOT", "Which value when several achieve the ratio")
                .value_parser(EnumValueParser::<RootArg>::new())
                .default_value("largest"),
        ])
        .args(SetupArgs::args())
        .arg(json_flag())
        .group(
            clap::ArgGroup::new("target")
                .args(["ratio", "frequency"])
                .required(true),
        )
}

fn optimize_command() -> clap::Command {
    clap::Command::new("optimize")
        .about(
            "Search a scenario's parameters by particle swarm to minimize one of its summary entries",
        )
        .args([
            positional("scenario", "SCENARIO", SCENARIO_HELP),
            repeated(
                "param",
                "NAME=LO..HI",
                "A searched parameter NAME=LO..HI (repeatable; default: the scenario's `optimize` section)",
            )
            .allow_hyphen_values(true),
            option(
                "objective", "OBJECTIVE",
                "What to minimize: a summary entry's name, or MEASURE:OUTPUT[:VALUE][@FROM] such as settling:u1:0.01@10 (default: the section's `objective`)",
            ),
            option(
                "swarm", "SWARM",
                "Particles in the swarm (default: the section's, else 20)",
            )
            .value_parser(value_parser!(usize)),
            option(
                "iterations", "ITERATIONS",
                "Iterations after the initial swarm (default: the section's, else 30)",
            )
            .value_parser(value_parser!(usize)),
            option("seed", "SEED", "Random seed (default: the section's, else 1)")
                .value_parser(value_parser!(u64)),
            out_option("Output folder (convergence history CSV and plot)"),
            json_flag(),
            SolverChoice::arg(),
        ])
}

fn sweep_command() -> clap::Command {
    clap::Command::new("sweep")
        .about("Run a scenario over a grid of parameter values, in parallel: one CSV row per run")
        .args([
            positional("scenario", "SCENARIO", SCENARIO_HELP),
            repeated(
                "param",
                "NAME=LO..HI:N",
                "A swept parameter NAME=LO..HI:N (N values, ends included) or NAME=VALUE (repeatable)",
            )
            .allow_hyphen_values(true),
            option(
                "shard", "K/N",
                "Run only the K-th of N equal parts of the grid (e.g. a job array's task)",
            )
            ,
            out_option("Output folder"),
            option(
                "file", "FILE",
                "Output file (default DIR/<stem>_sweep.csv, or DIR/<stem>_sweep_K_of_N.csv); its JSON sidecar is the same path with .json for .csv",
            ),
            SolverChoice::arg(),
            json_flag(),
        ])
}

fn merge_command() -> clap::Command {
    clap::Command::new("merge")
        .about(
            "Join the shard files of one sweep (each with its JSON sidecar) into one file, checking that every run is there once",
        )
        .args([
            Arg::new("files")
                .value_name("FILES")
                .help("The shard files")
                .action(ArgAction::Append),
            option(
                "out",
                "OUT",
                "The merged file (its sidecar: the same path with .json for .csv)",
            )
            .required(true),
            json_flag(),
        ])
}

fn list_command() -> clap::Command {
    clap::Command::new("list")
        .about("List the built-in models with their coordinates, parameters and inputs")
        .arg(json_flag())
}

fn emit_command() -> clap::Command {
    clap::Command::new("emit")
        .about("Write a model's generated code: DIR/NAME.rs (Rust), or DIR/NAME.h and DIR/NAME.c (C99)")
        .args([
            positional("model", "MODEL", MODEL_HELP),
            option("lang", "LANG", "Language of the code")
                .value_parser(EnumValueParser::<Lang>::new())
                .default_value("rust"),
            out_option("Output folder"),
            json_flag(),
        ])
}

/// `emit --lang`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Lang {
    Rust,
    C,
}

impl ValueEnum for Lang {
    fn value_variants<'a>() -> &'a [Self] {
        &[Lang::Rust, Lang::C]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(match self {
            Lang::Rust => "rust",
            Lang::C => "c",
        }))
    }
}

#[derive(Clone, Copy, Debug)]
enum SolverArg {
    Generated,
    Generic,
}

impl ValueEnum for SolverArg {
    fn value_variants<'a>() -> &'a [Self] {
        &[SolverArg::Generated, SolverArg::Generic]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(match self {
            SolverArg::Generated => "generated",
            SolverArg::Generic => "generic",
        }))
    }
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
#[derive(Debug)]
struct SolverChoice {
    solver: Option<SolverArg>,
}

impl SolverChoice {
    fn arg() -> Arg {
        option(
            "solver",
            "SOLVER",
            "Which solver serves the model (default: the generated code for a built-in model, \
             the generic solver for a model file that is not built in)",
        )
        .value_parser(EnumValueParser::<SolverArg>::new())
    }

    fn from_matches(m: &ArgMatches) -> SolverChoice {
        SolverChoice {
            solver: optional(m, "solver"),
        }
    }

    fn get(&self) -> Option<Solver> {
        self.solver.map(SolverArg::solver)
    }
}

#[derive(Clone, Copy, Debug)]
enum Format {
    Text,
    Latex,
    Sympy,
}

impl ValueEnum for Format {
    fn value_variants<'a>() -> &'a [Self] {
        &[Format::Text, Format::Latex, Format::Sympy]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(match self {
            Format::Text => "text",
            Format::Latex => "latex",
            Format::Sympy => "sympy",
        }))
    }
}

#[derive(Clone, Copy, Debug)]
enum RootArg {
    Largest,
    Smallest,
}

impl ValueEnum for RootArg {
    fn value_variants<'a>() -> &'a [Self] {
        &[RootArg::Largest, RootArg::Smallest]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(match self {
            RootArg::Largest => "largest",
            RootArg::Smallest => "smallest",
        }))
    }
}

/// The state, locks and values shared by `modes` and `tune`.
#[derive(Debug)]
struct SetupArgs {
    at: Vec<String>,
    lock: Option<String>,
    set: Vec<String>,
    input: Vec<String>,
    t: f64,
    solver: SolverChoice,
}

impl SetupArgs {
    fn args() -> [Arg; 6] {
        [
            repeated(
                "at",
                "STATE",
                "State: NAME=VALUE of coordinates and rates (NAME_d), comma-separated (others 0)",
            )
            .allow_hyphen_values(true),
            option(
                "lock",
                "COORDS",
                "Coordinates held fixed, comma-separated, or `none` (default: those without stiffness)",
            ),
            set_option(),
            input_option(),
            time_option(),
            SolverChoice::arg(),
        ]
    }

    fn from_matches(m: &ArgMatches) -> SetupArgs {
        SetupArgs {
            at: strings(m, "at"),
            lock: optional(m, "lock"),
            set: strings(m, "set"),
            input: strings(m, "input"),
            t: one(m, "t"),
            solver: SolverChoice::from_matches(m),
        }
    }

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

/// A subcommand with its arguments (see the `*_command` functions for their help).
#[derive(Debug)]
enum Command {
    Eval {
        model: String,
        t: f64,
        q: String,
        qd: String,
        set: Vec<String>,
        input: Vec<String>,
        solver: SolverChoice,
        json: bool,
    },
    Derive {
        model: String,
        format: Format,
        stats: bool,
        partials: bool,
        small: Option<String>,
        order: u32,
        json: bool,
    },
    Simulate {
        scenario: String,
        out: String,
        json: bool,
        solver: SolverChoice,
        /// `--view`: write the 3-D view too, so made.
        view: Option<crate::view::ViewOptions>,
    },
    Modes {
        model: String,
        setup: SetupArgs,
        matrices: bool,
        json: bool,
    },
    Tune {
        model: String,
        ratio: Option<String>,
        frequency: Option<f64>,
        mode: Option<usize>,
        param: String,
        pair: Option<String>,
        range: Option<String>,
        root: RootArg,
        setup: SetupArgs,
        json: bool,
    },
    Optimize {
        scenario: String,
        params: Vec<String>,
        objective: Option<String>,
        swarm: Option<usize>,
        iterations: Option<usize>,
        seed: Option<u64>,
        out: String,
        json: bool,
        solver: SolverChoice,
    },
    Sweep {
        scenario: String,
        params: Vec<String>,
        shard: Option<String>,
        out: String,
        file: Option<String>,
        solver: SolverChoice,
        json: bool,
    },
    Merge {
        files: Vec<String>,
        out: String,
        json: bool,
    },
    List {
        json: bool,
    },
    Emit {
        model: String,
        lang: Lang,
        out: String,
        json: bool,
    },
}

impl Command {
    /// Whether `--json` was given.
    fn json(&self) -> bool {
        match self {
            Command::Eval { json, .. }
            | Command::Derive { json, .. }
            | Command::Simulate { json, .. }
            | Command::Modes { json, .. }
            | Command::Tune { json, .. }
            | Command::Optimize { json, .. }
            | Command::Sweep { json, .. }
            | Command::Merge { json, .. }
            | Command::List { json }
            | Command::Emit { json, .. } => *json,
        }
    }
}

/// A failed command: what it printed anyway (the report of a run that stopped, written to
/// stdout) and why it failed (to stderr).
#[derive(Debug, Default)]
pub struct Failure {
    /// The report printed despite the failure (empty for most errors).
    pub output: String,
    /// The error.
    pub message: String,
}

impl From<String> for Failure {
    fn from(message: String) -> Failure {
        Failure {
            output: String::new(),
            message,
        }
    }
}

/// The text of an error as printed: one JSON object `{"error": "..."}` under `--json`,
/// else the message; a message quoting a huge argument or listing thousands of names is
/// cut to stay short.
pub fn error_text(message: &str, json: bool) -> String {
    let e = kanegen_frontend::diagnostics::clip(message.trim_end().to_owned(), 2000);
    if json {
        json!({ "error": e }).to_string()
    } else {
        e
    }
}

/// Runs the program with the given arguments; the report goes to stdout, errors to
/// stderr (as JSON under `--json`).
pub fn run(cli: Cli) -> ExitCode {
    let json = cli.command.json();
    match dispatch(cli) {
        Ok(out) => {
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(f) => {
            print!("{}", f.output);
            eprintln!("{}", error_text(&f.message, json));
            ExitCode::FAILURE
        }
    }
}

/// Runs one command; its output, or its failure.
fn dispatch(cli: Cli) -> Result<String, Failure> {
    match cli.command {
        Command::Simulate {
            scenario,
            out,
            json,
            solver,
            view,
        } => simulate(&scenario, &out, json, solver.get(), view.as_ref()),
        command => dispatch_report(command).map_err(Failure::from),
    }
}

/// Runs a command that prints nothing when it fails; its output, or the message of its
/// error. One arm per command, each only handing the parsed arguments to the command's
/// function.
fn dispatch_report(command: Command) -> Result<String, String> {
    use crate::analysis::{commands, optimize, sweep};
    match command {
        Command::Eval {
            model,
            t,
            q,
            qd,
            set,
            input,
            solver,
            json: _,
        } => {
            let req = EvalRequest {
                model,
                t,
                q: parse_vector(&q).map_err(|e| format!("--q: {e}"))?,
                qd: parse_vector(&qd).map_err(|e| format!("--qd: {e}"))?,
                set: parse_assignments(&set).map_err(|e| format!("--set: {e}"))?,
                inputs: parse_assignments(&input).map_err(|e| format!("--input: {e}"))?,
                solver: solver.get(),
            };
            Ok(format!("{}\n", evaluate(&req)?))
        }
        Command::Derive {
            model,
            format,
            stats,
            partials,
            small,
            order,
            json,
        } => {
            let format = match format {
                Format::Text => kanegen_derive::text::Format::Text,
                Format::Latex => kanegen_derive::text::Format::Latex,
                Format::Sympy => {
                    return derive_sympy(&model, stats, partials, small.is_some() || order != 1);
                }
            };
            if partials {
                partials_conflict(stats, small.as_deref(), order)
                    .map_or_else(|| derive_partials(&model, format, json), Err)
            } else if stats {
                derive_stats(&model, json)
            } else {
                derive_equations(&model, format, small.as_deref(), order, json)
            }
        }
        Command::Simulate { .. } => unreachable!("simulate is dispatched on its own"),
        Command::Modes {
            model,
            setup,
            matrices,
            json,
        } => commands::modes_command(&model, &setup.setup(), matrices, json),
        Command::Tune {
            model,
            ratio,
            frequency,
            mode,
            param,
            pair,
            range,
            root,
            setup,
            json,
        } => {
            let args = commands::TuneArgs {
                param,
                ratio,
                frequency,
                mode,
                pair,
                range,
                root: match root {
                    RootArg::Largest => crate::analysis::tune::Root::Largest,
                    RootArg::Smallest => crate::analysis::tune::Root::Smallest,
                },
            };
            commands::tune_command(&model, &setup.setup(), &args, json)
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
        } => optimize::optimize_command(&optimize::OptimizeArgs {
            scenario,
            params,
            objective,
            swarm,
            iterations,
            seed,
            out,
            json,
            solver: solver.get(),
        }),
        Command::Sweep {
            scenario,
            params,
            shard,
            out,
            file,
            solver,
            json,
        } => sweep::sweep_command(&sweep::SweepArgs {
            scenario,
            params,
            shard,
            out,
            file,
            solver: solver.get(),
            json,
        }),
        Command::Merge { files, out, json } => sweep::merge_command(&files, &out, json),
        Command::List { json } if json => Ok(list_json()),
        Command::List { .. } => Ok(list_text()),
        Command::Emit {
            model,
            lang,
            out,
            json,
        } => emit(&model, lang, &out, json),
    }
}

/// `emit`: the model's Rust module, or its C header and source, written into `out`;
/// reports the files written.
fn emit(model: &str, lang: Lang, out: &str, json: bool) -> Result<String, String> {
    let source = resolve(model)?;
    let (text, origin) = (source.text(), source.origin());
    let files: Vec<(String, String)> = match lang {
        Lang::Rust => {
            let code = kanegen_derive::generate(text, origin).map_err(|e| e.to_string())?;
            let name = kanegen_frontend::diagnostics::stem(origin);
            vec![(format!("{name}.rs"), code)]
        }
        Lang::C => {
            let c = kanegen_derive::generate_c(text, origin)?;
            vec![
                (format!("{}.h", c.name), c.header),
                (format!("{}.c", c.name), c.source),
            ]
        }
    };
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create `{out}`: {e}"))?;
    let mut paths = Vec::new();
    for (file, code) in &files {
        let path = std::path::Path::new(out).join(file);
        std::fs::write(&path, code)
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
        paths.push(path.display().to_string());
    }
    let lang = match lang {
        Lang::Rust => "rust",
        Lang::C => "c",
    };
    let name = kanegen_frontend::diagnostics::stem(origin);
    if json {
        return Ok(format!(
            "{}\n",
            json!({ "model": name, "origin": origin, "lang": lang, "files": paths })
        ));
    }
    Ok(format!("wrote {}\n", paths.join(" and ")))
}

/// `NAME=VALUE` assignments.
fn parse_assignments(list: &[String]) -> Result<Vec<(String, f64)>, String> {
    list.iter().map(|s| parse_assignment(s)).collect()
}

/// `derive --stats`: the operation counts of the emitted functions of `model`.
fn derive_stats(model: &str, json: bool) -> Result<String, String> {
    let source = resolve(model)?;
    let (_, st) = kanegen_derive::generate_with_stats(source.text(), source.origin())
        .map_err(|e| e.to_string())?;
    if json {
        let fns: serde_json::Map<String, serde_json::Value> = st
            .functions
            .iter()
            .map(|(n, c)| {
                let counts = json!({"add": c.add, "mul": c.mul, "div": c.div, "sqrt": c.sqrt, "trig": c.trig, "cmp": c.cmp, "total": c.total()});
                (n.clone(), counts)
            })
            .collect();
        return Ok(format!("{}\n", json!({ "model": model, "functions": fns })));
    }
    let mut out = format!(
        "operation counts of the emitted functions of {} (after CSE)\n",
        source.origin()
    );
    let w = st
        .functions
        .iter()
        .map(|(n, _)| n.len())
        .max()
        .unwrap_or(0)
        .max(18);
    out += &format!(
        "{:<w$} {:>7} {:>7} {:>5} {:>5} {:>5} {:>5} {:>7}\n",
        "function", "add", "mul", "div", "sqrt", "trig", "cmp", "total"
    );
    for (n, c) in &st.functions {
        out += &format!(
            "{n:<w$} {:>7} {:>7} {:>5} {:>5} {:>5} {:>5} {:>7}\n",
            c.add,
            c.mul,
            c.div,
            c.sqrt,
            c.trig,
            c.cmp,
            c.total()
        );
    }
    Ok(out)
}

/// Why `derive --partials` does not combine with the other options given, if it does not.
fn partials_conflict(stats: bool, small: Option<&str>, order: u32) -> Option<String> {
    let with = if stats {
        "--stats"
    } else if small.is_some() {
        "--small"
    } else if order != 1 {
        "--order"
    } else {
        return None;
    };
    Some(format!(
        "--partials prints the tables of partial velocities of the exact kinematics; it does not combine with {with}"
    ))
}

/// `derive --partials`: the partial angular velocities and partial velocities of every
/// body and named point of `model`, as text, LaTeX or JSON.
fn derive_partials(
    model: &str,
    format: kanegen_derive::text::Format,
    json: bool,
) -> Result<String, String> {
    use kanegen_derive::partials;
    if json && matches!(format, kanegen_derive::text::Format::Latex) {
        return Err(
            "--json prints the partial velocities as text; it does not combine with --format latex"
                .into(),
        );
    }
    let source = resolve(model)?;
    let (mut m, eq) = kanegen_derive::derive_checked(source.text(), source.origin())
        .map_err(|e| e.to_string())?;
    let p = partials::partials(&mut m, &eq);
    if !json {
        return Ok(partials::tables(&mut m, &p, format));
    }
    let a = &mut m.arena;
    let mut bodies = serde_json::Map::new();
    for b in &p.bodies {
        let angular = partials::strings(a, &b.angular);
        let velocity = partials::strings(a, &b.velocity);
        bodies.insert(
            b.name.clone(),
            json!({ "angular": angular, "velocity": velocity }),
        );
    }
    let mut points = serde_json::Map::new();
    for pt in &p.points {
        let velocity = partials::strings(a, &pt.velocity);
        points.insert(
            pt.name.clone(),
            json!({ "body": pt.body, "velocity": velocity }),
        );
    }
    let doc = json!({ "model": m.name, "speeds": p.speeds, "bodies": bodies, "points": points });
    Ok(format!(
        "{doc}
"
    ))
}

/// `derive --format sympy`: the exact equations of `model` as one JSON document that
/// SymPy reads (`kanegen_derive::sympy`; `--json` changes nothing, it is JSON already).
fn derive_sympy(model: &str, stats: bool, partials: bool, small: bool) -> Result<String, String> {
    if stats || partials || small {
        return Err("--format sympy writes the exact equations; it does not combine with --stats, --partials, --small or --order".into());
    }
    let source = resolve(model)?;
    let (mut m, eq) = kanegen_derive::derive_checked(source.text(), source.origin())
        .map_err(|e| e.to_string())?;
    Ok(kanegen_derive::sympy::document(&mut m, &eq))
}

/// The highest truncation order `derive --order` accepts.
pub const MAX_ORDER: u32 = 16;

/// `derive`: the exact equations of `model` as text, LaTeX or JSON, or their
/// truncation in the `small` coordinates to `order`.
fn derive_equations(
    model: &str,
    format: kanegen_derive::text::Format,
    small: Option<&str>,
    order: u32,
    json: bool,
) -> Result<String, String> {
    if order > MAX_ORDER {
        return Err(format!(
            "--order {order} is more than {MAX_ORDER}: a truncation keeps terms up to a small order (the number of terms grows combinatorially with it)"
        ));
    }
    let source = resolve(model)?;
    if small.is_none() && order != 1 {
        return Err(
            "--order applies to a truncation: give the small coordinates with --small".into(),
        );
    }
    if json && (small.is_some() || matches!(format, kanegen_derive::text::Format::Latex)) {
        return Err("--json prints the exact equations as text; it does not combine with --small or --format latex".into());
    }
    let (mut m, eq) = kanegen_derive::derive_checked(source.text(), source.origin())
        .map_err(|e| e.to_string())?;
    if json {
        let lines = kanegen_derive::text::coefficient_lines(&mut m, &eq);
        let obj: serde_json::Map<String, serde_json::Value> = lines
            .iter()
            .map(|l| (l.label.clone(), json!(m.arena.display(l.expr).to_string())))
            .collect();
        let coords: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
        let doc = json!({ "model": m.name, "coordinates": coords, "equations": obj });
        return Ok(format!("{doc}\n"));
    }
    let Some(small) = small else {
        return Ok(kanegen_derive::text::equations(&mut m, &eq, format));
    };
    let mut idx = Vec::new();
    for name in small.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        match m.coords.iter().position(|c| c.name == name) {
            Some(i) => idx.push(i),
            None => {
                let names: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
                return Err(format!(
                    "--small: unknown coordinate `{name}`; coordinates: {}",
                    names.join(", ")
                ));
            }
        }
    }
    if idx.is_empty() {
        let names: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
        return Err(format!(
            "--small names no coordinate; give the small ones, comma-separated (coordinates: {})",
            names.join(", ")
        ));
    }
    Ok(kanegen_derive::text::truncated_text(
        &mut m, &eq, &idx, order, format,
    ))
}

/// `list --json`: the built-in models with their coordinates, parameters, inputs and
/// points.
fn list_json() -> String {
    let list: Vec<serde_json::Value> = kanegen_models::MODELS
        .iter()
        .map(|m| {
            let params: serde_json::Map<String, serde_json::Value> = m
                .parameters()
                .iter()
                .zip(m.default_parameters())
                .map(|(n, v)| ((*n).to_owned(), json!(v)))
                .collect();
            json!({
                "name": m.name(), "origin": m.origin(), "description": m.description(),
                "coordinates": m.coordinates(), "speeds": m.speeds(), "dependent_speeds": m.dependent_speeds(), "parameters": params, "inputs": m.inputs(), "points": m.points(),
            })
        })
        .collect();
    format!("{}\n", json!({ "models": list }))
}

/// `list`: the built-in models, a few lines each.
fn list_text() -> String {
    let or_none = |v: Vec<String>| {
        if v.is_empty() {
            "(none)".to_owned()
        } else {
            v.join(", ")
        }
    };
    let mut out = String::new();
    for m in kanegen_models::MODELS {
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
        if m.speeds() != m.coordinates() {
            out += &format!("  speeds:      {}\n", m.speeds().join(", "));
        }
        if !m.dependent_speeds().is_empty() {
            out += &format!("  dependent:   {}\n", m.dependent_speeds().join(", "));
        }
        let params = m
            .parameters()
            .iter()
            .zip(m.default_parameters())
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        out += &format!("  parameters:  {}\n", or_none(params));
        let inputs = m.inputs().iter().map(|s| (*s).to_owned()).collect();
        out += &format!("  inputs:      {}\n", or_none(inputs));
        if !m.points().is_empty() {
            out += &format!("  points:      {}\n", m.points().join(", "));
        }
    }
    out
}

/// `simulate`: runs the scenario, writes its CSV and plot and reports the summary; a run
/// that stops early still writes and reports what it computed, and fails.
fn simulate(
    arg: &str,
    out: &str,
    json: bool,
    solver: Option<Solver>,
    view: Option<&crate::view::ViewOptions>,
) -> Result<String, Failure> {
    use crate::sim::{report, run};
    let (_, sc) = crate::analysis::study::Study::open(arg, solver)?;
    let start = std::time::Instant::now();
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} simulating [{bar:40}] t = {msg} s")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let duration = sc.duration;
    let run = if view.is_some() {
        run::run_recording
    } else {
        run::run
    };
    let traj = run(&sc, &mut |t| {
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
        report::plot(&traj, &sc, &format!("{} ({})", sc.name, sc.model.name())),
    )
    .map_err(|e| format!("cannot write `{svg_path}`: {e}"))?;
    let html_path = format!("{out}/{}.html", sc.name);
    let exaggeration = match view {
        Some(opts) if !traj.t.is_empty() => {
            let scene = crate::view::Scene::build(&sc, &traj, opts)?;
            std::fs::write(&html_path, crate::view::html(&scene))
                .map_err(|e| format!("cannot write `{html_path}`: {e}"))?;
            Some(scene.exaggeration)
        }
        _ => None,
    };
    let text = if json {
        let mut doc = json!({
            "scenario": sc.name, "model": sc.model.name(), "solver": sc.model.solver(), "csv": csv_path, "plot": svg_path,
            "samples": traj.t.len(), "steps": traj.counts.accepted, "rejected": traj.counts.rejected,
            "evaluations": traj.counts.evaluations, "wall_seconds": wall, "error": traj.error,
            "summary": report::summary_json(&sc, &summary),
        });
        if let Some((i, v)) = sc.tuned {
            doc["tuned"] = json!({"parameter": sc.model.parameters()[i], "value": v});
        }
        if let Some((beams, absorbers)) = exaggeration {
            doc["view"] = json!({"html": html_path, "exaggeration": {"beams": beams, "absorbers": absorbers}});
        }
        format!("{doc}\n")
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
            s += "summary (peaks with their absolute time; settling, decay and steady in s after their window's start `from`):\n";
            s += &report::summary_text(&sc, &summary);
        }
        match exaggeration {
            Some(_) => {
                s += &format!("wrote {csv_path}, {svg_path} and {html_path} (the 3-D view)\n")
            }
            None => s += &format!("wrote {csv_path} and {svg_path}\n"),
        }
        s
    };
    match &traj.error {
        // Everything computed up to the failure is written and reported; the run still
        // fails.
        Some(e) => Err(Failure {
            output: text,
            message: if json {
                format!("the run stopped at {e}")
            } else {
                format!("error: the run stopped at {e}")
            },
        }),
        None => Ok(text),
    }
}

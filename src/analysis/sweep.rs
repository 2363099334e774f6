//! `kanegen sweep`: a scenario run over a grid of parameter values, in parallel, one CSV
//! row per run; `--shard K/N` runs only the K-th of N equal parts of the grid (for a
//! cluster's job array), and `kanegen merge` joins the parts into the file one unsharded
//! sweep writes.
//!
//! Run `r` of the grid is numbered in row-major order, the first parameter slowest. Shard
//! `K` of `N` takes runs `⌊(K−1)T/N⌋ .. ⌊KT/N⌋` of `T`. Each file starts with a comment
//! line naming the scenario, the solver, the grid and the shard, then a header:
//! `run, <parameters…>, [<tuned parameter>,] <summary entries…>, error`.

use std::fmt::Write as _;

use rayon::prelude::*;

use super::study::{RunResult, Study};
use crate::sim::scenario::Scenario;

/// Most runs a sweep's grid may have (10^8); a shard file's header may not claim more.
pub const MAX_RUNS: usize = 100_000_000;

/// One swept parameter: `NAME=LO..HI:N` (N values, ends included) or `NAME=V` (one). Its
/// values are computed when asked for ([`Axis::value`]), never stored, so an axis costs
/// nothing however many values it has.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Parameter name.
    pub name: String,
    /// The first value.
    pub lo: f64,
    /// The last value.
    pub hi: f64,
    /// How many values (1 for `NAME=V`).
    pub n: usize,
    /// As written (for the file's comment).
    pub text: String,
}

impl Axis {
    /// Its number of values.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether it has no values (never: a parsed axis has at least one).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Its `i`-th value (`0 ≤ i < n`): `lo + (hi − lo) i/(n − 1)`, the last exactly `hi`.
    pub fn value(&self, i: usize) -> f64 {
        if i + 1 == self.n {
            self.hi
        } else {
            self.lo + (self.hi - self.lo) * i as f64 / (self.n - 1) as f64
        }
    }
}

/// Parses `NAME=LO..HI:N` (2 ≤ N ≤ [`MAX_RUNS`]) or `NAME=V`.
pub fn parse_axis(text: &str) -> Result<Axis, String> {
    let bad = || format!("`{text}` is not NAME=LO..HI:N (N values from LO to HI) or NAME=VALUE");
    let (name, spec) = text.split_once('=').ok_or_else(bad)?;
    let name = name.trim().to_owned();
    let (lo, hi, n) = match spec.split_once(':') {
        Some((range, n)) => {
            let (lo, hi) = super::commands::parse_range(range)?;
            let n: usize = n.trim().parse().map_err(|_| {
                format!(
                    "`{text}`: N must be a whole number from 2 to 10^8 (the most runs a sweep has)"
                )
            })?;
            if n < 2 {
                return Err(format!("`{text}`: a range needs N ≥ 2 values"));
            }
            if n > MAX_RUNS {
                return Err(format!(
                    "`{text}`: N is more than 10^8, the most runs a sweep has"
                ));
            }
            (lo, hi, n)
        }
        None => {
            let v: f64 = spec.trim().parse().map_err(|_| bad())?;
            if !v.is_finite() {
                return Err(bad());
            }
            (v, v, 1)
        }
    };
    Ok(Axis {
        name,
        lo,
        hi,
        n,
        text: text.trim().to_owned(),
    })
}

/// Parses `K/N` (1 ≤ K ≤ N).
pub fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard `{text}` is not K/N with 1 ≤ K ≤ N (e.g. 3/10)");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let k: usize = k.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The runs of shard `k` of `n` (1 ≤ k ≤ n) among `total`: `⌊(k−1)T/n⌋ .. ⌊kT/n⌋`,
/// computed in 128 bits (the products overflow 64 bits for large `k`, `n`).
pub fn shard_range(total: usize, k: usize, n: usize) -> std::ops::Range<usize> {
    let at = |k: usize| (k as u128 * total as u128 / n.max(1) as u128) as usize;
    at(k.saturating_sub(1))..at(k)
}

/// The parameter values of run `r`.
pub fn grid_point(axes: &[Axis], mut r: usize) -> Vec<f64> {
    let mut out = vec![0.0; axes.len()];
    for (i, a) in axes.iter().enumerate().rev() {
        out[i] = a.value(r % a.len());
        r /= a.len();
    }
    out
}

/// Options of `kanegen sweep`.
#[derive(Clone, Debug, Default)]
pub struct SweepArgs {
    /// Scenario path or stem.
    pub scenario: String,
    /// The axes, `NAME=LO..HI:N`.
    pub params: Vec<String>,
    /// `K/N`.
    pub shard: Option<String>,
    /// Output folder.
    pub out: String,
    /// Output file (default `DIR/<stem>_sweep.csv`, or `…_sweep_K_of_N.csv` for a shard).
    pub file: Option<String>,
    /// The solver of the scenario's model (`None`: generated code when built in).
    pub solver: Option<crate::source::Solver>,
}

fn fmt_value(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

/// Runs the sweep (or one shard of it) and writes its CSV.
pub fn sweep_command(args: &SweepArgs) -> Result<String, String> {
    let (study, sc) = Study::open(&args.scenario, args.solver)?;
    let axes = read_axes(&args.params, &sc)?;
    let total = axes
        .iter()
        .try_fold(1usize, |t, a| t.checked_mul(a.len()))
        .filter(|&t| t <= MAX_RUNS)
        .ok_or("the grid has more than 10^8 runs")?;
    let (k, n) = match &args.shard {
        Some(s) => parse_shard(s)?,
        None => (1, 1),
    };
    let path = match &args.file {
        Some(f) => f.clone(),
        None if n == 1 => format!("{}/{}_sweep.csv", args.out, sc.name),
        None => format!("{}/{}_sweep_{k}_of_{n}.csv", args.out, sc.name),
    };
    refuse_overwriting(&path, &[&study.origin, sc.model.origin()])?;
    let runs = shard_range(total, k, n);
    let names: Vec<String> = axes.iter().map(|a| a.name.clone()).collect();
    let overrides = |r: usize| -> Vec<(String, f64)> {
        names.iter().cloned().zip(grid_point(&axes, r)).collect()
    };
    // Fail early with the file's message if the first point does not load.
    study.load(&overrides(runs.start.min(total.saturating_sub(1))))?;

    let start = std::time::Instant::now();
    let results = run_grid(&study, runs.clone(), &overrides);
    let wall = start.elapsed().as_secs_f64();

    let grid: Vec<&str> = axes.iter().map(|a| a.text.as_str()).collect();
    let mut csv = format!(
        "# kanegen sweep of {} ({} solver): {total} runs over {}; shard {k}/{n}\n",
        study.origin,
        sc.model.solver(),
        grid.join(" ")
    );
    let failed = write_rows(&mut csv, &sc, &axes, runs.clone(), &results);
    write_file(&path, &csv)?;
    Ok(format!(
        "{} ({}, {} solver): runs {}..{} of {total} (shard {k}/{n}), {} failed, {wall:.1} s wall\nwrote {path}\n",
        sc.name,
        sc.model.name(),
        sc.model.solver(),
        runs.start,
        runs.end,
        failed
    ))
}

/// Refuses to write `out` when it is one of the `inputs` (the same file, by canonical
/// path: `./a.yaml` and `a.yaml` are one file); an output that does not exist yet is no
/// input.
fn refuse_overwriting(out: &str, inputs: &[&str]) -> Result<(), String> {
    let Ok(target) = std::fs::canonicalize(out) else {
        return Ok(());
    };
    for input in inputs {
        if std::fs::canonicalize(input).is_ok_and(|p| p == target) {
            return Err(format!(
                "the output file `{out}` is the input `{input}`: writing it would destroy the input; choose another --file or --out"
            ));
        }
    }
    Ok(())
}

/// The axes `NAME=LO..HI:N` of a sweep: at least one, each a parameter of the
/// scenario's model, none twice.
fn read_axes(params: &[String], sc: &Scenario) -> Result<Vec<Axis>, String> {
    if params.is_empty() {
        return Err("nothing to sweep: give --param NAME=LO..HI:N (repeatable)".into());
    }
    let axes: Vec<Axis> = params
        .iter()
        .map(|p| parse_axis(p).map_err(|e| format!("--param: {e}")))
        .collect::<Result<_, _>>()?;
    for a in &axes {
        if !sc.model.parameters().contains(&a.name.as_str()) {
            return Err(format!(
                "`{}` is not a parameter of model `{}`; parameters: {}",
                a.name,
                sc.model.name(),
                sc.model.parameters().join(", ")
            ));
        }
        if axes.iter().filter(|b| b.name == a.name).count() > 1 {
            return Err(format!("`{}` is swept twice", a.name));
        }
    }
    Ok(axes)
}

/// Runs `runs` of the grid in parallel, with a progress bar; results in run order.
fn run_grid(
    study: &Study,
    runs: std::ops::Range<usize>,
    overrides: &(dyn Fn(usize) -> Vec<(String, f64)> + Sync),
) -> Vec<RunResult> {
    let bar = indicatif::ProgressBar::new(runs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} sweeping [{bar:40}] {pos}/{len} runs, {elapsed} ({eta} left)",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let results = runs
        .into_par_iter()
        .map(|r| {
            let res = study.run(&overrides(r), None);
            bar.inc(1);
            res
        })
        .collect();
    bar.finish_and_clear();
    results
}

/// Writes the header and one row per run to `csv`; the number of failed runs.
fn write_rows(
    csv: &mut String,
    sc: &Scenario,
    axes: &[Axis],
    runs: std::ops::Range<usize>,
    results: &[RunResult],
) -> usize {
    let tuned_name = sc.tuned.map(|(i, _)| sc.model.parameters()[i]);
    let mut header = vec!["run".to_owned()];
    header.extend(axes.iter().map(|a| a.name.clone()));
    header.extend(tuned_name.map(str::to_owned));
    header.extend(sc.summary.iter().map(|s| s.name.clone()));
    header.push("error".into());
    let _ = writeln!(csv, "{}", header.join(","));
    let mut failed = 0;
    for (r, res) in runs.zip(results) {
        let mut row = vec![r.to_string()];
        row.extend(grid_point(axes, r).iter().map(|x| format!("{x}")));
        if tuned_name.is_some() {
            row.push(fmt_value(res.tuned));
        }
        for (i, _) in sc.summary.iter().enumerate() {
            row.push(fmt_value(res.summary.get(i).and_then(|v| v.value)));
        }
        row.push(match &res.error {
            Some(e) => {
                failed += 1;
                format!("\"{}\"", e.replace('"', "'"))
            }
            None => String::new(),
        });
        let _ = writeln!(csv, "{}", row.join(","));
    }
    failed
}

/// Writes `text` to `path`, creating its folder.
fn write_file(path: &str, text: &str) -> Result<(), String> {
    if let Some(dir) = std::path::Path::new(path).parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create `{}`: {e}", dir.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write `{path}`: {e}"))
}

/// The number of fields of a CSV row written by [`write_rows`] (commas inside the quoted
/// error do not separate fields), or `None` when a quote is left open (a row cut inside
/// its error).
fn fields(line: &str) -> Option<usize> {
    let mut n = 1;
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => n += 1,
            _ => {}
        }
    }
    (!quoted).then_some(n)
}

/// A shard file's text: it must be a regular file (a FIFO would block), ending in a line
/// end (a file without one was cut off, or is still being written).
fn read_shard(f: &str) -> Result<String, String> {
    let meta = std::fs::metadata(f).map_err(|e| format!("cannot read `{f}`: {e}"))?;
    if !meta.is_file() {
        return Err(format!("cannot read `{f}`: it is not a regular file"));
    }
    let text = std::fs::read_to_string(f).map_err(|e| format!("cannot read `{f}`: {e}"))?;
    if !text.is_empty() && !text.ends_with('\n') {
        let last = text.lines().last().unwrap_or("");
        let shown: String = last.chars().take(60).collect();
        return Err(format!(
            "`{f}` is cut short: its last line `{shown}` has no line end (is the shard still being written, or was the file truncated?)"
        ));
    }
    Ok(text)
}

/// `kanegen merge`: joins shard files of one sweep into the file the unsharded sweep
/// writes, checking that they belong together and cover every run once: no file twice,
/// no row cut short, no run outside the sweep, and `out` none of the files.
pub fn merge_command(files: &[String], out: &str) -> Result<String, String> {
    if files.is_empty() {
        return Err("give the shard files to merge".into());
    }
    let target = std::fs::canonicalize(out).ok();
    let mut seen: Vec<(std::path::PathBuf, &str)> = Vec::new();
    for f in files {
        let path = std::fs::canonicalize(f).map_err(|e| format!("cannot read `{f}`: {e}"))?;
        if let Some((_, first)) = seen.iter().find(|(p, _)| *p == path) {
            return Err(if first == f {
                format!("`{f}` is given twice")
            } else {
                format!("`{f}` is given twice (also as `{first}`)")
            });
        }
        if target.as_ref() == Some(&path) {
            return Err(format!(
                "--out `{out}` is the shard file `{f}`: writing it would destroy an input; choose another --out"
            ));
        }
        seen.push((path, f));
    }
    let mut grid: Option<(String, String, usize)> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    for f in files {
        let text = read_shard(f)?;
        let mut lines = text.lines();
        let comment = lines.next().unwrap_or("");
        let header = lines.next().unwrap_or("");
        let bad = || format!("`{f}` is not a file written by `kanegen sweep`");
        let body = comment
            .strip_prefix("# kanegen sweep of ")
            .ok_or_else(bad)?;
        let (what, _shard) = body.rsplit_once("; shard ").ok_or_else(bad)?;
        let total: usize = what
            .split_once(": ")
            .and_then(|(_, r)| r.split_once(" runs"))
            .and_then(|(t, _)| t.parse().ok())
            .ok_or_else(bad)?;
        if total > MAX_RUNS {
            return Err(format!(
                "`{f}` claims {total} runs, more than a sweep has (10^8)"
            ));
        }
        let columns = fields(header).ok_or_else(bad)?;
        match &grid {
            None => grid = Some((what.to_owned(), header.to_owned(), total)),
            Some((w, h, _)) if w == what && h == header => {}
            Some((w, _, _)) => {
                return Err(format!(
                    "`{f}` belongs to another sweep: `{what}` (the first file: `{w}`)"
                ));
            }
        }
        for (i, line) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
            let at = || format!("`{f}` line {}", i + 3);
            let r: usize = line
                .split(',')
                .next()
                .and_then(|x| x.parse().ok())
                .ok_or_else(|| format!("{}: a row without a run number: `{line}`", at()))?;
            if r >= total {
                return Err(format!(
                    "{}: run {r} is outside the sweep (runs 0..{total})",
                    at()
                ));
            }
            match fields(line) {
                Some(n) if n == columns => {}
                Some(n) => {
                    return Err(format!(
                        "{}: run {r} has {n} columns where the header has {columns} (a row cut short?)",
                        at()
                    ));
                }
                None => {
                    return Err(format!("{}: run {r} is cut inside its quoted error", at()));
                }
            }
            rows.push((r, line.to_owned()));
        }
    }
    let (what, header, total) = grid.expect("one file at least");
    rows.sort_by_key(|r| r.0);
    for w in rows.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(format!("run {} is in more than one file", w[0].0));
        }
    }
    // Every run is below `total` and none is twice: the missing ones are found by walking
    // the sorted runs, without a `total`-sized table.
    let missing = total - rows.len();
    if missing > 0 {
        let mut shown = Vec::new();
        let mut next = rows.iter().map(|r| r.0).peekable();
        let mut r = 0;
        while shown.len() < 10 && r < total {
            if next.peek() == Some(&r) {
                next.next();
            } else {
                shown.push(r.to_string());
            }
            r += 1;
        }
        return Err(format!(
            "{missing} of {total} runs are missing (runs {}{}): is a shard file left out?",
            shown.join(", "),
            if missing > 10 { ", …" } else { "" }
        ));
    }
    let mut csv = format!("# kanegen sweep of {what}; shard 1/1\n{header}\n");
    for (_, line) in &rows {
        csv.push_str(line);
        csv.push('\n');
    }
    write_file(out, &csv)?;
    Ok(format!(
        "merged {} files: {total} runs\nwrote {out}\n",
        files.len()
    ))
}

//! `hri pomdp bench`: the solver on every model of a folder, side by side with SARSOP's reference values
//! (`REFERENCE.md` in that folder), and POMCP's speed and returns on RockSample(7,8).
//!
//! Each solve and simulation runs in a child process (`hri pomdp solve --json`, `hri pomdp simulate --json`),
//! so that every model's peak memory is its own.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;
use serde_json::Value;

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Folder of `.pomdp` files with a REFERENCE.md (default: `pomdp-models` of $HRI_DATA, else of the
    /// repository's testdata/, which lacks RockSample_7_8: pass the full corpus's folder for the real table).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Seconds per model for the solver.
    #[arg(long, default_value_t = 60.0)]
    pub timeout: f64,
    /// Episodes to simulate each policy (default: twenty times the count SARSOP's reference used, at least
    /// 4000, so that our interval is under a quarter of the reference's width).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Only these models (file stems, comma separated).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Skip the solver part.
    #[arg(long)]
    pub no_solver: bool,
    /// Also run the POMCP part on RockSample_7_8.
    #[arg(long)]
    pub pomcp: bool,
    /// POMCP: episodes per configuration.
    #[arg(long, default_value_t = 20)]
    pub pomcp_episodes: usize,
    /// Where to write results.csv and results.json.
    #[arg(long, default_value = "bench-results")]
    pub out: PathBuf,
}

/// One row of REFERENCE.md.
#[derive(Clone, Debug, Default, Serialize)]
struct Reference {
    stop_precision: bool,
    /// SARSOP's solver seconds (its CPU time when it stopped).
    cpu_s: f64,
    lb: f64,
    ub: f64,
    /// Half a unit of the last digit REFERENCE.md prints for `ub`.
    ub_print_tolerance: f64,
    alpha: usize,
    sim_mean: f64,
    sim_low: f64,
    sim_high: f64,
    sim_n: usize,
    rss_mb: f64,
    wall_s: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
struct Row {
    model: String,
    sizes: String,
    time_s: f64,
    lower: f64,
    upper: f64,
    gap: f64,
    alphas: usize,
    rss_mb: f64,
    sim_mean: f64,
    sim_low: f64,
    sim_high: f64,
    sim_n: usize,
    load_s: f64,
    load_rss_mb: f64,
    /// Seconds (the model's load included) until our lower bound first reached SARSOP's final one, our
    /// upper bound SARSOP's, and both; `None` when the solve never did.
    to_ref_lb_s: Option<f64>,
    to_ref_ub_s: Option<f64>,
    to_ref_s: Option<f64>,
    reference: Option<Reference>,
    lb_ok: Option<bool>,
    ub_ok: Option<bool>,
    closed_ok: Option<bool>,
    sim_ok: Option<bool>,
    /// SARSOP's bounds within a tenth ([`TO_REFERENCE_SHARE`]) of its time: of the seconds it ran to its
    /// limit (60 s; network 30 s), or of `--timeout` where it closed the gap.
    fast_ok: Option<bool>,
    /// Peak memory at most SARSOP's.
    memory_ok: Option<bool>,
    /// The solve ended within 1% of `--timeout` (load included).
    limit_ok: bool,
}

/// The share of SARSOP's time in which our solver is to reach SARSOP's bounds (the target: SARSOP's 60 s
/// bounds in 6 s).
const TO_REFERENCE_SHARE: f64 = 0.1;

/// The seconds our solver has to reach `r`'s bounds: a tenth of what SARSOP ran to its limit, or of
/// `timeout` where SARSOP closed the gap.
fn fast_limit_s(r: &Reference, timeout: f64) -> f64 {
    let sarsop_s = if r.stop_precision || !r.cpu_s.is_finite() { timeout } else { r.cpu_s };
    TO_REFERENCE_SHARE * sarsop_s
}

/// When a solve's progress (`history` of `hri pomdp solve --json`, seconds from the solver's start) first
/// reached `reference`'s lower bound, its upper bound, and both, `load_s` added. The reference prints six
/// significant digits: a bound within half a unit of its last digit has reached it.
fn time_to_reference(solved: &Value, reference: &Reference, load_s: f64) -> [Option<f64>; 3] {
    let history = solved.get("history").and_then(Value::as_array).cloned().unwrap_or_default();
    let first = |reached: &dyn Fn(f64, f64) -> bool| {
        history
            .iter()
            .find(|p| reached(f(p, "lower_bound"), f(p, "upper_bound")))
            .map(|p| f(p, "time_s") + load_s)
    };
    let lb_tol = print_tolerance_of(reference.lb);
    let lb = |l: f64, _: f64| l >= reference.lb - lb_tol;
    let ub = |_: f64, u: f64| u <= reference.ub + reference.ub_print_tolerance;
    [first(&lb), first(&ub), first(&|l, u| lb(l, u) && ub(l, u))]
}

/// Half a unit of the sixth significant digit of `v`, REFERENCE.md's precision for the lower bounds.
fn print_tolerance_of(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return 0.0;
    }
    0.5 * 10f64.powi(v.abs().log10().floor() as i32 - 5)
}

fn num(s: &str) -> Option<f64> {
    let t = s.trim().replace('−', "-").replace('<', "");
    t.parse::<f64>().ok()
}

/// Reads both tables of REFERENCE.md into a map from model name (as written there) to values.
fn read_reference(path: &Path) -> Result<BTreeMap<String, Reference>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read `{}`", path.display()))?;
    let mut out: BTreeMap<String, Reference> = BTreeMap::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.trim().trim_matches('|').split('|').map(str::trim).collect();
        if cells.len() == 9 && num(cells[3]).is_some() {
            // | model | stop | cpu | lb | ub | gap | alphas | sim mean [lo, hi] (N) | rss |
            let (mean, lo, hi, n) = parse_sim(cells[7]).unwrap_or((f64::NAN, f64::NAN, f64::NAN, 0));
            out.insert(
                cells[0].to_string(),
                Reference {
                    stop_precision: cells[1].starts_with("precision"),
                    cpu_s: num(cells[2]).unwrap_or(f64::NAN),
                    lb: num(cells[3]).unwrap_or(f64::NAN),
                    ub: num(cells[4]).unwrap_or(f64::NAN),
                    ub_print_tolerance: print_tolerance(cells[4]),
                    alpha: cells[6].parse().unwrap_or(0),
                    sim_mean: mean,
                    sim_low: lo,
                    sim_high: hi,
                    sim_n: n,
                    rss_mb: num(cells[8]).unwrap_or(f64::NAN),
                    wall_s: None,
                },
            );
        } else if cells.len() >= 16 {
            // The "bounds over time" table: the wall time is the 14th column.
            let name = cells[0].split_whitespace().next().unwrap_or("");
            if let Some(r) = out.get_mut(name) {
                let w = cells[13];
                r.wall_s = if w.starts_with('<') { Some(0.01) } else { num(w) };
            }
        }
    }
    Ok(out)
}

/// Half a unit of the last printed digit: `32.8897` -> 5e-5.
fn print_tolerance(s: &str) -> f64 {
    let t = s.trim();
    let decimals = t.split_once('.').map_or(0, |(_, d)| d.chars().take_while(char::is_ascii_digit).count());
    0.5 * 10f64.powi(-(decimals as i32))
}

/// `19.34 [19.14, 19.54] (2000, pomdpeval; see note)` -> (mean, low, high, n).
fn parse_sim(s: &str) -> Option<(f64, f64, f64, usize)> {
    let (mean, rest) = s.split_once('[')?;
    let (ci, rest) = rest.split_once(']')?;
    let (lo, hi) = ci.split_once(',')?;
    let n = rest.trim().trim_start_matches('(').split(|c: char| !c.is_ascii_digit()).next()?.parse().ok()?;
    Some((num(mean)?, num(lo)?, num(hi)?, n))
}

fn reference_for<'a>(refs: &'a BTreeMap<String, Reference>, stem: &str) -> Option<&'a Reference> {
    refs.get(stem).or_else(|| {
        let lower = stem.to_lowercase();
        refs.iter().find(|(k, _)| k.to_lowercase() == lower).map(|(_, v)| v)
    })
}

fn run_json(args: &[String]) -> Result<Value> {
    let exe = std::env::current_exe().context("cannot find the hri executable")?;
    let out = Command::new(exe).args(args).output().context("cannot start a child hri process")?;
    if !out.status.success() {
        bail!("`hri {}` failed: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().rev().find(|l| l.trim_start().starts_with('{')).unwrap_or("{}");
    Ok(serde_json::from_str(last)?)
}

fn f(v: &Value, key: &str) -> f64 {
    v.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

pub fn run(args: &BenchArgs) -> Result<()> {
    let dir = match &args.models {
        Some(d) => d.clone(),
        None => crate::data::root(None).join("pomdp-models"),
    };
    let refs = read_reference(&dir.join("REFERENCE.md")).unwrap_or_default();
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create `{}`", args.out.display()))?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("cannot list `{}`", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("pomdp")))
        .collect();
    files.sort();
    let mut rows = Vec::new();
    if !args.no_solver {
        println!(
            "{:<16} {:>15} {:>7} {:>7} {:>11} {:>11} {:>11} {:>11} {:>9} {:>6} {:>6} {:>22} {:>22} {:>6} {:>6} {:>7} {:>7} {:>7} {:>7} {:>8}  verdict",
            "model",
            "S/A/O",
            "time_s",
            "ref_s",
            "lower",
            "ref_lower",
            "upper",
            "ref_upper",
            "gap",
            "alphas",
            "ref_a",
            "sim [95% CI]",
            "ref sim [95% CI]",
            "MB",
            "ref_MB",
            "load_s",
            "load_MB",
            "to_lb_s",
            "to_ub_s",
            "to_ref_s"
        );
    }
    for file in files.iter().filter(|_| !args.no_solver) {
        let stem = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        if !args.only.is_empty() && !args.only.iter().any(|o| o.eq_ignore_ascii_case(&stem)) {
            continue;
        }
        let reference = reference_for(&refs, &stem).cloned();
        let info = run_json(&["pomdp".into(), "info".into(), file.display().to_string(), "--json".into()])?;
        let sizes = format!("{}/{}/{}", f(&info, "states"), f(&info, "actions"), f(&info, "observations"));
        let policy = args.out.join(format!("{stem}.policy"));
        let solved = run_json(&[
            "pomdp".into(),
            "solve".into(),
            file.display().to_string(),
            "--timeout".into(),
            args.timeout.to_string(),
            "--quiet".into(),
            "--json".into(),
            // Progress every 0.05 s: the times to SARSOP's bounds come from it.
            "--progress-every".into(),
            "0.05".into(),
            "-o".into(),
            policy.display().to_string(),
        ])?;
        let episodes =
            args.episodes.unwrap_or_else(|| reference.as_ref().map_or(4000, |r| (20 * r.sim_n).max(4000)));
        let sim = run_json(&[
            "pomdp".into(),
            "simulate".into(),
            file.display().to_string(),
            "--policy".into(),
            policy.display().to_string(),
            "--episodes".into(),
            episodes.to_string(),
            "--seed".into(),
            "1".into(),
            "--json".into(),
        ])?;
        let (lower, upper) = (f(&solved, "lower_bound"), f(&solved, "upper_bound"));
        let time_s = f(&solved, "time_s") + f(&solved, "load_time_s");
        let gap = upper - lower;
        let [to_ref_lb_s, to_ref_ub_s, to_ref_s] = reference
            .as_ref()
            .map_or([None; 3], |r| time_to_reference(&solved, r, f(&solved, "load_time_s")));
        let rss_mb = f(&solved, "peak_rss_mb");
        let fast_ok =
            reference.as_ref().map(|r| to_ref_s.is_some_and(|t| t <= fast_limit_s(r, args.timeout)));
        let memory_ok = reference.as_ref().filter(|r| r.rss_mb.is_finite()).map(|r| rss_mb <= r.rss_mb);
        let limit_ok = time_s <= 1.01 * args.timeout;
        let (lb_ok, ub_ok, closed_ok, sim_ok) = match &reference {
            Some(r) => (
                Some(lower >= r.lb - 0.005 * r.lb.abs()),
                // REFERENCE.md prints six significant digits: compare within half a unit of the last one.
                Some(upper <= r.ub + r.ub_print_tolerance),
                r.stop_precision.then(|| gap <= 1e-3 && r.wall_s.is_none_or(|w| time_s <= w.max(0.01))),
                Some(f(&sim, "mean") >= r.sim_low),
            ),
            None => (None, None, None, None),
        };
        let row = Row {
            model: stem.clone(),
            sizes,
            time_s,
            lower,
            upper,
            gap,
            alphas: f(&solved, "alpha_vectors") as usize,
            rss_mb,
            sim_mean: f(&sim, "mean"),
            sim_low: f(&sim, "ci_low"),
            sim_high: f(&sim, "ci_high"),
            sim_n: episodes,
            load_s: f(&info, "load_time_s"),
            load_rss_mb: f(&info, "peak_rss_mb"),
            to_ref_lb_s,
            to_ref_ub_s,
            to_ref_s,
            reference,
            lb_ok,
            ub_ok,
            closed_ok,
            sim_ok,
            fast_ok,
            memory_ok,
            limit_ok,
        };
        print_row(&row);
        rows.push(row);
    }
    if !rows.is_empty() {
        write_results(&args.out, &rows)?;
        let fails: Vec<String> = rows
            .iter()
            .flat_map(|r| {
                let mut v = Vec::new();
                if r.lb_ok == Some(false) {
                    v.push(format!("{}: lower bound", r.model));
                }
                if r.ub_ok == Some(false) {
                    v.push(format!("{}: upper bound", r.model));
                }
                if r.closed_ok == Some(false) {
                    v.push(format!("{}: not closed to 1e-3 within SARSOP's time", r.model));
                }
                if r.sim_ok == Some(false) {
                    v.push(format!("{}: simulated return below the reference interval", r.model));
                }
                if r.fast_ok == Some(false) {
                    let limit = r.reference.as_ref().map_or(f64::NAN, |x| fast_limit_s(x, args.timeout));
                    v.push(format!(
                        "{}: SARSOP's bounds {} (the target {limit:.2} s)",
                        r.model,
                        r.to_ref_s.map_or("never reached".into(), |t| format!("reached only at {t:.2} s"))
                    ));
                }
                if r.memory_ok == Some(false) {
                    let rf = r.reference.as_ref().map_or(f64::NAN, |x| x.rss_mb);
                    v.push(format!("{}: {:.0} MB against SARSOP's {rf:.0}", r.model, r.rss_mb));
                }
                if !r.limit_ok {
                    v.push(format!("{}: {:.2} s, past the time limit by over 1%", r.model, r.time_s));
                }
                v
            })
            .collect();
        if fails.is_empty() {
            println!("all targets met on {} models", rows.len());
        } else {
            println!("targets missed: {}", fails.join("; "));
        }
        println!("results: {}", args.out.join("results.csv").display());
    }
    if args.pomcp {
        pomcp_bench(&dir, args)?;
    }
    Ok(())
}

fn verdict(r: &Row) -> String {
    let mark = |x: Option<bool>, name: &str| match x {
        Some(true) => format!("{name}:ok"),
        Some(false) => format!("{name}:MISS"),
        None => String::new(),
    };
    [
        mark(r.lb_ok, "lb"),
        mark(r.ub_ok, "ub"),
        mark(r.closed_ok, "closed"),
        mark(r.sim_ok, "sim"),
        mark(r.fast_ok, "fast"),
        mark(r.memory_ok, "mem"),
        mark(Some(r.limit_ok), "limit"),
    ]
    .into_iter()
    .filter(|s| !s.is_empty())
    .collect::<Vec<_>>()
    .join(" ")
}

fn print_row(r: &Row) {
    let rf = r.reference.as_ref();
    let opt = |x: Option<f64>, prec: usize| {
        x.filter(|v| v.is_finite()).map_or("-".to_string(), |v| format!("{v:.prec$}"))
    };
    println!(
        "{:<16} {:>15} {:>7.2} {:>7} {:>11.5} {:>11} {:>11.5} {:>11} {:>9.5} {:>6} {:>6} {:>22} {:>22} {:>6.0} {:>6} {:>7.3} {:>7.0} {:>7} {:>7} {:>8}  {}",
        r.model,
        r.sizes,
        r.time_s,
        opt(rf.and_then(|x| x.wall_s), 2),
        r.lower,
        opt(rf.map(|x| x.lb), 5),
        r.upper,
        opt(rf.map(|x| x.ub), 5),
        r.gap,
        r.alphas,
        rf.map_or("-".into(), |x| x.alpha.to_string()),
        format!("{:.3} [{:.3},{:.3}]", r.sim_mean, r.sim_low, r.sim_high),
        rf.map_or("-".into(), |x| format!("{:.3} [{:.3},{:.3}]", x.sim_mean, x.sim_low, x.sim_high)),
        r.rss_mb,
        opt(rf.map(|x| x.rss_mb), 0),
        r.load_s,
        r.load_rss_mb,
        opt(r.to_ref_lb_s, 2),
        opt(r.to_ref_ub_s, 2),
        opt(r.to_ref_s, 2),
        verdict(r)
    );
}

fn write_results(out: &Path, rows: &[Row]) -> Result<()> {
    let mut csv = std::fs::File::create(out.join("results.csv"))?;
    writeln!(
        csv,
        "model,sizes,load_s,load_rss_mb,time_s,lower,upper,gap,alphas,rss_mb,sim_mean,sim_ci_low,sim_ci_high,sim_n,ref_wall_s,ref_lower,ref_upper,ref_sim_mean,ref_sim_ci_low,ref_sim_ci_high,ref_rss_mb,to_ref_lb_s,to_ref_ub_s,to_ref_s,lb_ok,ub_ok,closed_ok,sim_ok,fast_ok,memory_ok,limit_ok"
    )?;
    for r in rows {
        let rf = r.reference.clone().unwrap_or_default();
        let b = |x: Option<bool>| x.map_or(String::new(), |v| v.to_string());
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.model,
            r.sizes,
            r.load_s,
            r.load_rss_mb,
            r.time_s,
            r.lower,
            r.upper,
            r.gap,
            r.alphas,
            r.rss_mb,
            r.sim_mean,
            r.sim_low,
            r.sim_high,
            r.sim_n,
            rf.wall_s.map_or(String::new(), |w| w.to_string()),
            rf.lb,
            rf.ub,
            rf.sim_mean,
            rf.sim_low,
            rf.sim_high,
            rf.rss_mb,
            r.to_ref_lb_s.map_or(String::new(), |t| t.to_string()),
            r.to_ref_ub_s.map_or(String::new(), |t| t.to_string()),
            r.to_ref_s.map_or(String::new(), |t| t.to_string()),
            b(r.lb_ok),
            b(r.ub_ok),
            b(r.closed_ok),
            b(r.sim_ok),
            b(r.fast_ok),
            b(r.memory_ok),
            r.limit_ok
        )?;
    }
    std::fs::write(out.join("results.json"), serde_json::to_string_pretty(rows)?)?;
    Ok(())
}

fn pomcp_bench(dir: &Path, args: &BenchArgs) -> Result<()> {
    // The file when the folder has it (checked against the generator), else the generated model written out.
    let rs = hri_pomdp::problems::RockSample::rs_7_8();
    let mut model = dir.join("RockSample_7_8.pomdp");
    if model.exists() {
        let file =
            hri_pomdp::Pomdp::from_path(&model).with_context(|| format!("loading {}", model.display()))?;
        rs.matches(&file).with_context(|| {
            format!("{} is not the model RockSample::rs_7_8() generates", model.display())
        })?;
        println!("{}: the generated RockSample(7,8) matches it", model.display());
    } else {
        model = args.out.join("RockSample_7_8.pomdp");
        rs.to_pomdp()?.write_path(&model).with_context(|| format!("writing {}", model.display()))?;
        println!(
            "{} is not there: generated RockSample(7,8) written to {}",
            dir.join("RockSample_7_8.pomdp").display(),
            model.display()
        );
    }
    println!();
    println!(
        "POMCP on RockSample_7_8 (1000 particles, exploration 20, tree reuse; rocks rows with mean backups), {} episodes per row",
        args.pomcp_episodes
    );
    println!(
        "{:<34} {:>14} {:>12} {:>26} {:>10}",
        "rollout, budget per step", "simulations/s", "vs pomdp_py", "discounted return [95% CI]", "time_s"
    );
    let mut csv =
        String::from("rollout,budget,simulations_per_s,ratio_to_pomdp_py,mean,ci_low,ci_high,episodes\n");
    let sims = |n: &str| vec!["--sims".to_string(), n.to_string()];
    let one_second = || vec!["--time-per-step".to_string(), "1".to_string()];
    // The rock-aware rollout returns noisy values: mean backups (see `PomcpParams::backup`).
    let rocks = |mut budget: Vec<String>| {
        budget.extend(["--backup".to_string(), "mean".to_string()]);
        budget
    };
    let configs: Vec<(&str, &str, Vec<String>)> = vec![
        ("random", "1k simulations", sims("1000")),
        ("blind", "1k simulations", sims("1000")),
        ("blind", "10k simulations", sims("10000")),
        ("blind", "100k simulations", sims("100000")),
        ("blind", "1 s", one_second()),
        ("rocks", "1k simulations", rocks(sims("1000"))),
        ("rocks", "10k simulations", rocks(sims("10000"))),
        ("rocks", "100k simulations", rocks(sims("100000"))),
        ("rocks", "1 s", rocks(one_second())),
    ];
    // pomdp_py's POMCP (Cython) on this machine kind: about 2,200 simulations per second (REFERENCE.md).
    const POMDP_PY_SIMS_PER_S: f64 = 2200.0;
    let mut one_second_rows: Vec<(String, f64, f64)> = Vec::new();
    for (rollout, budget, extra) in configs {
        let mut a: Vec<String> = vec![
            "pomdp".into(),
            "simulate".into(),
            model.display().to_string(),
            "--planner".into(),
            "pomcp".into(),
            "--rollout".into(),
            rollout.into(),
            "--exploration".into(),
            "20".into(),
            "--episodes".into(),
            args.pomcp_episodes.to_string(),
            "--seed".into(),
            "1".into(),
            "--json".into(),
        ];
        a.extend(extra);
        let v = run_json(&a)?;
        let sps = f(&v, "simulations_per_s");
        println!(
            "{:<34} {:>14.0} {:>11.0}x {:>26} {:>10.1}",
            format!("{rollout}, {budget}"),
            sps,
            sps / POMDP_PY_SIMS_PER_S,
            format!("{:.2} [{:.2}, {:.2}]", f(&v, "mean"), f(&v, "ci_low"), f(&v, "ci_high")),
            f(&v, "time_s")
        );
        if budget == "1 s" {
            one_second_rows.push((rollout.to_string(), f(&v, "mean"), f(&v, "ci_low")));
        }
        csv.push_str(&format!(
            "{rollout},{budget},{sps},{},{},{},{},{}\n",
            sps / POMDP_PY_SIMS_PER_S,
            f(&v, "mean"),
            f(&v, "ci_low"),
            f(&v, "ci_high"),
            args.pomcp_episodes
        ));
    }
    println!(
        "reference: pomdp_py POMCP about 2,200 simulations/s and a return of about 8.8; SARSOP's policy 20.8"
    );
    // The target: at least 50x pomdp_py's rate, and above 20 at 1 s per step with a sensible rollout.
    let best_1s =
        one_second_rows.iter().map(|(r, m, lo)| (r.as_str(), *m, *lo)).max_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((rollout, mean, low)) = best_1s {
        let verdict = if low > 20.0 {
            "met (the whole interval is above 20)"
        } else if mean > 20.0 {
            "met in the mean (the interval reaches below 20)"
        } else {
            "NOT met"
        };
        println!(
            "target (> 20 at 1 s per step): {verdict}: best {rollout} {mean:.2}, interval from {low:.2}"
        );
    }
    std::fs::write(args.out.join("pomcp.csv"), csv)?;
    Ok(())
}

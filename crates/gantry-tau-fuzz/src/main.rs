//! `gantry-tau-fuzz`: a seeded mutation fuzzer for the gantry-tau library on stable Rust.
//!
//! Each execution generates one input from the seed and its index (so any execution can be
//! replayed alone with `--replay INDEX`), runs it under `catch_unwind`, and counts
//!
//! - panics (the library must return errors on hostile input, never panic),
//! - hangs (a watchdog thread: an execution longer than `--hang-secs` is reported with its
//!   input and the process exits with code 3),
//! - non-finite numbers in successful results and failed round trips (a result written back
//!   that is then rejected),
//! - broken contracts of successful results (`more`): fewer poses than asked for, an `Ok` of
//!   an input or option holding a non-finite number, exported XML that is not well-formed or
//!   does not name the robot, a companion JSON that does not parse, a plan that exceeds a limit
//!   on a sample or an error message of more than one line,
//!
//! and records the slowest input. One summary line per target; the exit code is nonzero when
//! anything was found.
//!
//! Work and the hang limit: the library bounds the work of a simulation by caps sized for users
//! (5 × 10⁶ samples, 10⁷ RK4 steps: 125 times the paper's run, up to a minute and a gigabyte),
//! far beyond a 2 s watchdog, and lowering those caps to the watchdog would forbid legitimate
//! runs. So the fuzzer asks the library for the declared work of each simulation
//! (`SimulationConfig::work`, the caps' arithmetic on extreme numbers, fuzzed on every input)
//! and runs it only when that work fits `targets::HANG_MARGIN` of the hang limit at
//! `targets::SECONDS_PER_WORK_UNIT`; the others are counted in the summary as "accepted but not
//! run". A hang is then a run that took several times longer than its declared work allows:
//! non-termination or a cost that grows faster than the work, not a long legitimate run. The
//! planner likewise: a plan runs at its control rate only when its declared work (grid nodes +
//! the samples of a probe's duration, per round) fits the budget (`more::plan`).

mod more;
mod mutate;
mod targets;
mod xml;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use clap::Parser;

use targets::{Case, Ctx, Problem, TARGETS, cases, execute, generate};

/// Command-line options.
#[derive(Debug, Parser)]
#[command(
    name = "gantry-tau-fuzz",
    about = "Seeded mutation fuzzer for gantry-tau"
)]
struct Args {
    /// Executions per target (default: unlimited when --time-limit is given, else 10000).
    #[arg(long)]
    executions: Option<u64>,
    /// Seed of the input generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Target: all, robot, csv, kinematics, dynamics, calibration, simulation,
    /// general_calibration, pose_design, identification, export, plan, instruments, or a comma-separated
    /// list.
    #[arg(long, default_value = "all")]
    target: String,
    /// Wall-clock budget in seconds for the whole run, shared equally by the targets.
    #[arg(long)]
    time_limit: Option<f64>,
    /// An execution longer than this many seconds is a hang.
    #[arg(long, default_value_t = 2.0)]
    hang_secs: f64,
    /// Skip a named case (e.g. `kinematics.state_conditioning_extreme`); repeatable.
    #[arg(long)]
    skip: Vec<String>,
    /// Run only execution INDEX of the (single) target and print its input in full.
    #[arg(long)]
    replay: Option<u64>,
    /// List the cases of every target and exit.
    #[arg(long)]
    list: bool,
    /// Findings printed per case (with their replay commands).
    #[arg(long, default_value_t = 3)]
    show: usize,
}

/// What the watchdog needs to know about the running execution.
struct Current {
    started: Instant,
    target: &'static str,
    case: &'static str,
    index: u64,
    /// `None` while no execution is running.
    running: bool,
}

/// A finding, reported on stderr.
struct Finding {
    case: &'static str,
    index: u64,
    what: String,
}

/// Counts of one target.
#[derive(Default)]
struct Stats {
    executions: u64,
    panics: u64,
    non_finite: u64,
    round_trip: u64,
    contract: u64,
    slowest: Option<(Duration, &'static str, u64)>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let mut targets: Vec<&'static str> = Vec::new();
    for name in args.target.split(',') {
        if name == "all" {
            targets.extend(TARGETS);
        } else if let Some(t) = TARGETS.iter().find(|t| **t == name) {
            targets.push(t);
        } else {
            eprintln!(
                "error: unknown --target `{name}` (expected all, {}, or a comma-separated list)",
                TARGETS.join(", ")
            );
            return ExitCode::from(2);
        }
    }
    if args.list {
        for t in TARGETS {
            for c in cases(t) {
                println!("{}", c.name);
            }
        }
        return ExitCode::SUCCESS;
    }
    let known = |s: &str| TARGETS.iter().any(|t| cases(t).iter().any(|c| c.name == s));
    if let Some(bad) = args.skip.iter().find(|s| !known(s)) {
        eprintln!("error: unknown case `{bad}` in --skip (see --list)");
        return ExitCode::from(2);
    }
    if !(args.hang_secs.is_finite() && args.hang_secs > 0.0) {
        eprintln!("error: --hang-secs must be > 0");
        return ExitCode::from(2);
    }
    if let Some(t) = args.time_limit
        && !(t.is_finite() && t > 0.0)
    {
        eprintln!("error: --time-limit must be > 0");
        return ExitCode::from(2);
    }
    let ctx = Arc::new(Ctx::new(args.hang_secs));
    let enabled: Vec<Vec<&'static Case>> = targets
        .iter()
        .map(|t| {
            cases(t)
                .iter()
                .filter(|c| !args.skip.iter().any(|s| s == c.name))
                .collect()
        })
        .collect();

    if let Some(index) = args.replay {
        if targets.len() != 1 {
            eprintln!("error: --replay needs one --target");
            return ExitCode::from(2);
        }
        let (case, input) = generate(&ctx, &enabled[0], args.seed, index);
        println!(
            "case {case}, execution {index}, seed {}:\n{input:#?}",
            args.seed
        );
        let start = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| execute(&ctx, &input)));
        println!("took {:.3} s: {outcome:?}", start.elapsed().as_secs_f64());
        return if matches!(outcome, Ok(Ok(()))) {
            ExitCode::SUCCESS
        } else {
            ExitCode::FAILURE
        };
    }

    // Panics are counted, not printed by the default hook; the last message is kept.
    let last_panic: Arc<Mutex<String>> = Arc::new(Mutex::new(String::new()));
    {
        let last_panic = Arc::clone(&last_panic);
        std::panic::set_hook(Box::new(move |info| {
            if let Ok(mut m) = last_panic.lock() {
                *m = info.to_string();
            }
        }));
    }
    let current = Arc::new(Mutex::new(Current {
        started: Instant::now(),
        target: "",
        case: "",
        index: 0,
        running: false,
    }));
    let done = Arc::new(AtomicBool::new(false));
    let watchdog = {
        let current = Arc::clone(&current);
        let done = Arc::clone(&done);
        let ctx = Arc::clone(&ctx);
        let enabled = enabled.clone();
        let targets = targets.clone();
        let limit = Duration::from_secs_f64(args.hang_secs);
        let seed = args.seed;
        std::thread::spawn(move || {
            while !done.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(50));
                let Ok(c) = current.lock() else { return };
                if c.running && c.started.elapsed() > limit {
                    let t = targets.iter().position(|t| *t == c.target).unwrap_or(0);
                    let (_, input) = generate(&ctx, &enabled[t], seed, c.index);
                    eprintln!(
                        "HANG: case {} execution {} ran over {:.1} s (replay: --target {} --seed {seed} --replay {}); input: {}",
                        c.case,
                        c.index,
                        limit.as_secs_f64(),
                        c.target,
                        c.index,
                        short(&format!("{input:?}"))
                    );
                    println!("{}: hang in {} (execution {})", c.target, c.case, c.index);
                    std::process::exit(3);
                }
            }
        })
    };

    let per_target = args
        .time_limit
        .map(|t| Duration::from_secs_f64(t / targets.len() as f64));
    let max_executions = args.executions.unwrap_or(if per_target.is_some() {
        u64::MAX
    } else {
        10_000
    });
    let mut any = false;
    for (ti, target) in targets.iter().enumerate() {
        let begin = Instant::now();
        let mut stats = Stats::default();
        let mut findings: Vec<Finding> = Vec::new();
        for index in 0..max_executions {
            if per_target.is_some_and(|b| begin.elapsed() > b) {
                break;
            }
            let (case, input) = generate(&ctx, &enabled[ti], args.seed, index);
            let started = Instant::now();
            if let Ok(mut c) = current.lock() {
                *c = Current {
                    started,
                    target,
                    case,
                    index,
                    running: true,
                };
            }
            let outcome = catch_unwind(AssertUnwindSafe(|| execute(&ctx, &input)));
            let took = started.elapsed();
            if let Ok(mut c) = current.lock() {
                c.running = false;
            }
            stats.executions += 1;
            if stats.slowest.is_none_or(|(d, _, _)| took > d) {
                stats.slowest = Some((took, case, index));
            }
            let what = match outcome {
                Ok(Ok(())) => continue,
                Ok(Err(Problem::NonFinite(w))) => {
                    stats.non_finite += 1;
                    format!("non-finite value in an Ok result: {w}")
                }
                Ok(Err(Problem::RoundTrip(w))) => {
                    stats.round_trip += 1;
                    format!("round trip: {w}")
                }
                Ok(Err(Problem::Contract(w))) => {
                    stats.contract += 1;
                    format!("broken contract: {w}")
                }
                Err(_) => {
                    stats.panics += 1;
                    let msg = last_panic.lock().map(|m| m.clone()).unwrap_or_default();
                    format!("panic: {}", msg.replace('\n', " "))
                }
            };
            findings.push(Finding { case, index, what });
        }
        report(
            &ctx,
            target,
            &enabled[ti],
            args.seed,
            &stats,
            &findings,
            args.show,
        );
        any |= !findings.is_empty();
    }
    done.store(true, Ordering::Relaxed);
    let _ = watchdog.join();
    if any {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// Prints the findings (the first `show` of each case) on stderr and the summary line.
fn report(
    ctx: &Ctx,
    target: &str,
    enabled: &[&'static Case],
    seed: u64,
    stats: &Stats,
    findings: &[Finding],
    show: usize,
) {
    let mut shown: Vec<(&str, usize)> = Vec::new();
    for f in findings {
        let n = match shown.iter_mut().find(|(c, _)| *c == f.case) {
            Some((_, n)) => {
                *n += 1;
                *n
            }
            None => {
                shown.push((f.case, 1));
                1
            }
        };
        if n <= show {
            let (_, input) = generate(ctx, enabled, seed, f.index);
            eprintln!(
                "FINDING {} execution {} (replay: --target {target} --seed {seed} --replay {}): {}; input: {}",
                f.case,
                f.index,
                f.index,
                short(&f.what),
                short(&format!("{input:?}"))
            );
        }
    }
    let per_case: Vec<String> = shown.iter().map(|(c, n)| format!("{c}×{n}")).collect();
    let slowest = stats.slowest.map_or_else(
        || "-".to_owned(),
        |(d, case, index)| format!("{:.2} ms ({case} #{index})", d.as_secs_f64() * 1e3),
    );
    let not_run = ctx.not_run.swap(0, Ordering::Relaxed);
    println!(
        "{target}: {} executions, {} panics, 0 hangs, {} non-finite, {} round-trip failures, {} broken contracts, slowest {slowest}{}{}",
        stats.executions,
        stats.panics,
        stats.non_finite,
        stats.round_trip,
        stats.contract,
        if target == "plan" {
            let probe_failed = ctx.plan_probe_failed.swap(0, Ordering::Relaxed);
            format!(
                "; not run at their control rate: {not_run} plans over the budget of {} grid nodes + samples per round or {} samples, {probe_failed} whose probe failed",
                ctx.plan_budget,
                more::MAX_FUZZ_SAMPLES
            )
        } else if not_run == 0 {
            String::new()
        } else {
            format!(
                "; {not_run} simulations accepted but not run (declared work over the budget of {} samples + RK4 steps)",
                ctx.simulation_budget
            )
        },
        if per_case.is_empty() {
            String::new()
        } else {
            format!("; findings: {}", per_case.join(", "))
        }
    );
}

/// `s` cut to 400 characters.
fn short(s: &str) -> String {
    if s.chars().count() <= 400 {
        s.to_owned()
    } else {
        let cut: String = s.chars().take(400).collect();
        format!("{cut}…")
    }
}

//! `drape regress SUITE.toml`. Exit codes: 0 every case passes (or was re-blessed by
//! `--update`), 1 a case failed, errored or has a changed FMU, 2 bad suite, output path or
//! usage (before anything runs), 3 interrupted by SIGINT, SIGTERM or SIGHUP (workers
//! stopped, temporary folders removed, the reports written with the unfinished cases as
//! errors).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::{junit, line, render, run, Options, RegressError, Suite};
use crate::output::Interrupt;

#[derive(Args, Debug)]
pub struct RegressArgs {
    /// Suite file (TOML; docs/regression.md).
    pub suite: PathBuf,
    /// Cases run at once, each in its own worker process (default: the number of CPUs).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Rewrite the baseline of every case that does not pass, with its provenance.
    #[arg(long)]
    pub update: bool,
    /// Write a JUnit XML report.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Write report.md, report.html, the worker CSVs and the failing plots into DIR.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Run only cases whose name matches (`*`, `?` wildcards; else a substring).
    #[arg(long, value_name = "PATTERN")]
    pub filter: Option<String>,
}

/// How a run ended, for the exit code.
enum End {
    Passed,
    NotPassed,
    Interrupted,
}

fn go(a: &RegressArgs) -> Result<End, RegressError> {
    // From here on SIGINT/SIGTERM/SIGHUP stop the run (see the module documentation of
    // `regress`); a second signal of the same kind kills at once.
    let interrupt = Interrupt::install().map_err(|source| RegressError::Io {
        path: PathBuf::from("<signal handlers>"),
        source,
    })?;
    let suite = Suite::load(&a.suite)?;
    let exe = std::env::current_exe().map_err(|source| RegressError::Io {
        path: PathBuf::from("drape"),
        source,
    })?;
    let jobs = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let opts = Options {
        exe,
        jobs,
        update: a.update,
        filter: a.filter.clone(),
        report_dir: a.report.clone(),
        junit: a.junit.clone(),
        interrupt: Some(interrupt),
    };
    let selected = suite
        .cases
        .iter()
        .filter(|c| {
            a.filter
                .as_deref()
                .is_none_or(|p| super::suite::matches(p, &c.name))
        })
        .count();
    eprintln!(
        "drape regress {}: {selected} of {} cases, {} worker(s){}",
        a.suite.display(),
        suite.cases.len(),
        jobs.max(1),
        if a.update { ", --update" } else { "" }
    );
    let outcome = run(&suite, &opts, &|r| println!("{}", line(r)))?;
    print!("{}", render(&outcome));
    if let Some(j) = &a.junit {
        junit::write(&outcome, j)?;
        println!("JUnit report: {}", j.display());
    }
    if let Some(d) = &a.report {
        println!("report: {}", d.join("report.html").display());
    }
    Ok(if let Some(sig) = outcome.interrupted {
        eprintln!("drape regress: interrupted by {sig}");
        End::Interrupted
    } else if outcome.passed() {
        End::Passed
    } else {
        End::NotPassed
    })
}

pub fn main(a: &RegressArgs) -> ExitCode {
    match go(a) {
        Ok(End::Passed) => ExitCode::SUCCESS,
        Ok(End::NotPassed) => ExitCode::from(1),
        Ok(End::Interrupted) => ExitCode::from(3),
        Err(e) => {
            eprintln!("drape regress: error: {e}");
            ExitCode::from(2)
        }
    }
}

//! `cargo run --release -p ibrod-validation -- [--section NAME]`: rerun the
//! paper's checks and the literature rows with this code and rewrite
//! VALIDATION.md and its pictures.

use clap::Parser;
use ibrod::cli::{BackendArgs, CONTROL, catch_signals, in_loop, interrupted};
use ibrod_validation::budget::Budget;
use ibrod_validation::validate::{self, Paths};
use std::path::PathBuf;
use std::process::ExitCode;

/// Run the paper's checks with this code and write VALIDATION.md (about 6.5 hours on 2 cores).
#[derive(Parser)]
#[command(name = "ibrod-validation", version)]
struct Args {
    /// Directory for the runs; completed runs found there are reused.
    #[arg(long, default_value = "runs/validation")]
    work: PathBuf,
    /// The report to write.
    #[arg(long, default_value = "VALIDATION.md")]
    report: PathBuf,
    /// Directory for the report's pictures.
    #[arg(long, default_value = "assets/validation")]
    images: PathBuf,
    /// Every study at toy size (16³, a few steps): checks the pipeline in seconds, not the physics.
    #[arg(long)]
    smoke: bool,
    /// Regenerate only this section of the existing report, in place (between its
    /// `<!-- validate:NAME -->` markers; appended when absent): crossings, table4, open-rods, driven-rods, contact, dna-ring.
    #[arg(long, value_name = "NAME")]
    section: Option<String>,
    #[command(flatten)]
    backend: BackendArgs,
}

impl Args {
    fn exec(self) -> anyhow::Result<()> {
        let paths = Paths {
            work: self.work,
            report: self.report,
            images: self.images,
        };
        validate::check_paths(&paths)?;
        let budget = if self.smoke {
            Budget::smoke()
        } else {
            Budget::full()
        };
        let backend = self.backend.backend();
        if let Some(name) = self.section {
            validate::run_section(&name, &paths, &budget, &backend)?;
            println!("ibrod: wrote section {name} of {}", paths.report.display());
            return Ok(());
        }
        catch_signals();
        match in_loop(|| validate::run(&paths, &budget, &backend, &CONTROL)) {
            Ok(_) => {
                println!("ibrod: wrote {}", paths.report.display());
                Ok(())
            }
            Err(e) if interrupted(&e).is_some() => {
                eprintln!(
                    "ibrod: run the same command again to continue; completed runs in {} are reused",
                    paths.work.display()
                );
                Err(e)
            }
            Err(e) => Err(e),
        }
    }
}

fn main() -> ExitCode {
    ibrod::cli::log::install();
    ibrod::cli::exit(Args::parse().exec())
}

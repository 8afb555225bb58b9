//! The printer for the library's `log` records: the one place that decides
//! which line goes to stdout and which to stderr, so the library never
//! prints and a caller that is not the command line (a Python session, a
//! sweep driver) routes the same records its own way.
//!
//! - `info!` is a result or a step of a command: stdout, as written.
//! - `warn!` is something the user should look at: stderr, after
//!   `warning: `.
//! - `error!` is a failure the command survives (a case that blew up, a
//!   size that could not be measured): stderr, as written.
//! - `info!(target: "stderr", …)`: a note that belongs beside the errors
//!   (the checkpoint written on Ctrl-C): stderr, as written.
//!
//! `debug!` and `trace!` are dropped unless `IBROD_LOG=debug`.

use log::{Level, LevelFilter, Log, Metadata, Record};
use std::io::Write;

/// Where [`STDERR`]-targeted records go.
pub const STDERR: &str = "stderr";

struct Printer {
    max: LevelFilter,
}

impl Log for Printer {
    fn enabled(&self, m: &Metadata) -> bool {
        m.level() <= self.max
    }

    fn log(&self, r: &Record) {
        if !self.enabled(r.metadata()) {
            return;
        }
        // A closed pipe (`ibrod … | head`) must not panic the run.
        let _ = match (r.level(), r.target()) {
            (Level::Warn, _) => writeln!(std::io::stderr(), "warning: {}", r.args()),
            (Level::Error, _) | (_, STDERR) => writeln!(std::io::stderr(), "{}", r.args()),
            (Level::Info, _) => writeln!(std::io::stdout(), "{}", r.args()),
            _ => writeln!(std::io::stderr(), "[{}] {}", r.level(), r.args()),
        };
    }

    fn flush(&self) {
        let _ = std::io::stdout().flush();
        let _ = std::io::stderr().flush();
    }
}

/// Install the printer (once; later calls do nothing).
pub fn install() {
    let max = match std::env::var("IBROD_LOG").as_deref() {
        Ok("debug") => LevelFilter::Debug,
        Ok("trace") => LevelFilter::Trace,
        _ => LevelFilter::Info,
    };
    if log::set_boxed_logger(Box::new(Printer { max })).is_ok() {
        log::set_max_level(max);
    }
}

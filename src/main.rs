//! The `ibrod` command line; everything it does is in `ibrod::cli`.

fn main() -> std::process::ExitCode {
    ibrod::cli::main()
}

//! The `esosmc` command line (its commands in [`cli`]).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}

//! The `filament` command line: parses arguments and calls the library.

use clap::error::ErrorKind;
use clap::Parser;
use filament::cli::{self, args::Cli};
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let parsed = match Cli::try_parse() {
        Ok(c) => c,
        // --help, --version and a bare `filament` print as clap prints them.
        Err(e)
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) =>
        {
            e.exit()
        }
        // A usage error is one line on stderr, like every other error, so
        // that scripts can report it as they report a bad spec.
        Err(e) => {
            eprintln!("{}", cli::one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match cli::execute(&parsed) {
        Ok(out) => {
            if !out.is_empty() {
                // A reader that closed the pipe early (`| head`) is not an error.
                let _ = writeln!(std::io::stdout().lock(), "{out}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{}", cli::one_line(&e.to_string()));
            ExitCode::FAILURE
        }
    }
}

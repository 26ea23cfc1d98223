//! Command-line conventions shared by every binary: errors are one line, prefixed by the
//! program name, with a non-zero exit.

use clap::Parser;

/// Parses the command line; on a usage error prints `prog: <what was wrong>` on one line and
/// exits with status 2 (`--help` and `--version` print as usual).
pub fn parse_or_exit<T: Parser>(prog: &str) -> T {
    T::try_parse().unwrap_or_else(|e| {
        if !e.use_stderr() {
            e.exit();
        }
        let text = e.to_string();
        let first = text
            .lines()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("invalid arguments");
        eprintln!("{prog}: {}", first.trim_start_matches("error: "));
        std::process::exit(2);
    })
}

/// Prints `prog: error` (with its causes, on one line) and exits with status 1.
pub fn fail(prog: &str, e: &dyn std::fmt::Display) -> ! {
    let text = e.to_string().replace('\n', "; ");
    eprintln!("{prog}: {text}");
    std::process::exit(1);
}

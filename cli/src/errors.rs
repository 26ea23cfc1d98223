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
        eprintln!("{prog}: {}", one_line(&e.to_string()));
        std::process::exit(2);
    })
}

/// A clap usage error on one line: every line of its message before the usage, joined (a
/// missing argument's name is on the line after "were not provided:").
pub fn one_line(text: &str) -> String {
    let what: Vec<&str> = text
        .lines()
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    if what.is_empty() {
        return "invalid arguments".into();
    }
    what.join(" ").trim_start_matches("error: ").to_string()
}

/// Prints `prog: error` (with its causes, on one line) and exits with status 1.
pub fn fail(prog: &str, e: &dyn std::fmt::Display) -> ! {
    let text = e.to_string().replace('\n', "; ");
    eprintln!("{prog}: {text}");
    std::process::exit(1);
}

#[cfg(test)]
mod tests {
    use super::one_line;

    #[test]
    fn a_usage_error_keeps_what_was_missing() {
        let clap = "error: the following required arguments were not provided:\n  --clock <CLOCK>\n\nUsage: plant --clock <CLOCK>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line(clap),
            "the following required arguments were not provided: --clock <CLOCK>"
        );
        assert_eq!(
            one_line("error: unexpected argument '--x' found\n\nUsage: p\n"),
            "unexpected argument '--x' found"
        );
        assert_eq!(one_line(""), "invalid arguments");
    }
}

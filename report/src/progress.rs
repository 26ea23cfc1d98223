//! The bench's progress bars (indicatif, on stderr): one style for every long command.

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar in the bench's style: `label [bar] pos/len eta`.
pub fn progress(len: u64, label: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    let style = ProgressStyle::with_template(
        "{prefix:>12} [{bar:32}] {pos:>4}/{len} {msg} ({elapsed}, eta {eta})",
    )
    .expect("valid template")
    .progress_chars("=> ");
    pb.set_style(style);
    pb.set_prefix(label.to_string());
    pb
}

/// Finishes a bar made by [`progress`] and ends its line (the next output starts below it).
pub fn finish(pb: &ProgressBar, message: &str) {
    pb.finish_with_message(message.to_string());
    if !pb.is_hidden() {
        eprintln!();
    }
}

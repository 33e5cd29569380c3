//! Progress bars on stderr (hidden when stderr is not a terminal).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar for `len` steps of the named work.
pub fn bar(name: &str, len: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} {elapsed}")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style.progress_chars("=> "));
    bar.set_prefix(name.to_string());
    bar
}

/// One bar for a stage that reports one target.
pub struct Single(ProgressBar);

impl Single {
    /// A bar named `name`, its length set when the stage plans its work.
    pub fn new(name: &str) -> Single {
        Single(bar(name, 0))
    }
}

impl irispath_converters::convert::Progress for Single {
    fn planned(&self, _: irispath_converters::convert::Target, total: u64) {
        self.0.set_length(total);
    }
    fn advance(&self, _: irispath_converters::convert::Target, n: u64) {
        self.0.inc(n);
    }
    fn finished(&self, _: irispath_converters::convert::Target) {
        self.0.finish_and_clear();
    }
}

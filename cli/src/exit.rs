//! Exit codes of the binary.

/// Everything went as asked.
pub const SUCCESS: u8 = 0;
/// An error stopped the command.
pub const FAILURE: u8 = 1;
/// Bad arguments (clap uses it too).
pub const USAGE: u8 = 2;
/// Finished, but damaged data was skipped (`--salvage`).
pub const DATA_LOST: u8 = 3;
/// Finished, and verification found problems.
pub const VERIFY_FAILED: u8 = 4;

/// The error and its causes on one line, `outer: cause: ...`, leaving out a cause whose text
/// the line already holds (library errors often print their source in their own message).
pub fn describe(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn causes_printed_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = anyhow::Error::new(io)
            .context("x.bag: gone")
            .context("opening the run");
        assert_eq!(describe(&e), "opening the run: x.bag: gone");
        let e = anyhow::anyhow!("inner").context("outer");
        assert_eq!(describe(&e), "outer: inner");
    }
}

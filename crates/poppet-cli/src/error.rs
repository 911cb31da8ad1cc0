//! The command line's error: a one-line message; `main` prints it and exits with code 2.

use std::fmt;

/// A failure of a command, as a message for the user.
#[derive(Debug)]
pub struct CliError(pub String);

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<poppet::Error> for CliError {
    fn from(e: poppet::Error) -> Self {
        CliError(e.to_string())
    }
}

impl From<poppet_render::RenderError> for CliError {
    fn from(e: poppet_render::RenderError) -> Self {
        CliError(e.0)
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        CliError(format!("i/o: {e}"))
    }
}

impl From<csv::Error> for CliError {
    fn from(e: csv::Error) -> Self {
        CliError(format!("csv: {e}"))
    }
}

impl From<serde_json::Error> for CliError {
    fn from(e: serde_json::Error) -> Self {
        CliError(format!("json: {e}"))
    }
}

impl CliError {
    /// A TOML error of the file `path` (text `text`) on one line: `path:line:column: what`.
    pub fn toml(path: &std::path::Path, text: &str, e: &toml::de::Error) -> Self {
        let at = e.span().map(|s| s.start).unwrap_or(0).min(text.len());
        let before = &text[..at];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        let what = e.message().lines().next().unwrap_or("invalid TOML").trim();
        CliError(format!("{}:{line}:{col}: {what}", path.display()))
    }

    /// A clap usage error on one line (its usage and help lines left out).
    pub fn clap(e: &clap::Error) -> Self {
        let msg = e.to_string();
        let line = msg
            .lines()
            .take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:"))
            .map(|l| l.trim().trim_start_matches("error: "))
            .collect::<Vec<_>>()
            .join(" ");
        CliError(format!("{line} (poppet help for usage)"))
    }
}

/// Result of a command.
pub type CliResult<T> = Result<T, CliError>;

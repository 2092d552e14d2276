//! Argument helpers shared by the commands: whether a flag was given, and
//! the refusal of flags that would do nothing in the mode a command runs in.

use anyhow::bail;
use clap::parser::ValueSource;
use clap::ArgMatches;

/// Whether `name` was given on the command line (not merely defaulted).
pub fn given(m: &ArgMatches, name: &str) -> bool {
    m.try_get_raw(name).ok().flatten().is_some()
        && m.value_source(name) == Some(ValueSource::CommandLine)
}

/// An error naming the first of `flags` given on the command line, with
/// `why` (what the flag needs), so that no flag is silently ignored.
pub fn refuse(m: &ArgMatches, flags: &[&str], why: &str) -> anyhow::Result<()> {
    if let Some(flag) = flags.iter().find(|f| given(m, f)) {
        bail!("--{flag} does nothing here: {why}");
    }
    Ok(())
}

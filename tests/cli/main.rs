//! The `cobble` binary as a user runs it: commands, reports, the README's commands.
//!
//! One test binary of four (cli, library, formats, studies; README "Tests"): one link of the
//! dependencies for all its modules, the helpers in `tests/common`.

#[path = "../common/mod.rs"]
mod common;

// the TDMS builder of the hostile-structure tests, for logs laid out as a DAQ writes them
#[path = "../formats/builders.rs"]
#[allow(dead_code)]
mod builders;

mod commands;
mod read_options;
mod readme_commands;
mod report;
mod report_browser;
mod report_shard;
mod spectra_table;
mod time_domain_cli;

//! The `cobble` binary's front end: argument structs and parsers ([`args`], [`design`]) and, per
//! command, the call into the library and what it prints ([`commands`]). Only `main.rs` uses it.

pub mod args;
pub mod commands;
pub mod design;

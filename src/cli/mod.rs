//! The argument structs of the `cobble` binary, grouped by command family (only `main.rs`
//! uses them).

pub mod design;

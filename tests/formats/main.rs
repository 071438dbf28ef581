//! Reading logs: every format and writer, streaming, gaps, hostile and mutated files, the bad-input catalogue, polars interop.
//!
//! One test binary of four (cli, library, formats, studies; README "Tests"): one link of the
//! dependencies for all its modules, the helpers in `tests/common`.

#[path = "../common/mod.rs"]
mod common;

mod bad_input_catalogue;
mod builders;
mod fuzz_seeds;
mod gaps;
mod hostile;
mod hostile_structure;
mod ingest_daq;
mod ingest_formats;
mod mutants;
mod polars_interop;
mod selection;
mod streaming;

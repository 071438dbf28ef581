//! The craft file parser and its physical checks on arbitrary text; a craft that passes them
//! must build a model and converge or fail with a model error, never panic.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    common::craft(data);
});

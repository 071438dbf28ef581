//! The trial manifest parser on arbitrary bytes (a manifest whose logs do not exist must be an
//! error naming them, never a panic).
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    common::manifest(data);
});

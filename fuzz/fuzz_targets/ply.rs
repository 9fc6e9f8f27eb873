#![no_main]
//! Fuzzes the ply reader, validation and every writer (see `common.rs` for the properties).

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::check(data, quadlod::io::Format::Ply));

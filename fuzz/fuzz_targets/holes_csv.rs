//! The hole CSV reader on arbitrary text: an error or holes, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = rivet::task::parse_holes_csv(text, "fuzz.csv");
    }
});

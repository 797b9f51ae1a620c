//! The scene reader (JSON) on arbitrary text: an error or a scene, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let empty = std::env::temp_dir().join("rivet-fuzz-empty");
        let _ = std::fs::create_dir_all(&empty);
        let _ = rivet::task::parse_scene(text, "fuzz.json", &empty);
    }
});

//! The task file reader (TOML) on arbitrary text: an error or a task, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let empty = std::env::temp_dir().join("rivet-fuzz-empty");
        let _ = std::fs::create_dir_all(&empty);
        if let Ok(task) = rivet::task::parse_task(text, "fuzz.toml", &empty) {
            // A task that loads must resolve its vibration model or say why.
            let _ = task.vibration.resolve(task.robot.dof());
        }
    }
});

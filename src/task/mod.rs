//! The task: robot, tip, scene and holes, and every setting of the pipeline, from a TOML task
//! file or the embedded default. Every field is optional; paths are relative to the
//! task file; an unknown field is an error that names it.

mod file;
mod fingerprint;
mod holes;
mod scene;

pub use file::{default_task, load_robot, load_task_file, parse_task, CellSettings, JointValues, LimitSettings, OptimizeSettings, Order, PlanSettings, Station, Task, TimingSettings, DEFAULT_TASK_TOML};
pub use fingerprint::{fingerprint, is_default_panel, Fingerprint};
pub use holes::{load_holes_csv, parse_holes_csv, Hole};
pub use scene::{load_scene_file, panel64, parse_scene, Obstacle, ObstacleShape, Scene, PANEL64_JSON};

/// Bad input in a task, scene or hole file. Each names the file and the field or line.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    #[error("cannot read `{file}`: {message}")]
    Read { file: String, kind: std::io::ErrorKind, message: String },
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: {field}: {message}")]
    Invalid { file: String, field: String, message: String },
    #[error("{file}: robot: {source}")]
    Model { file: String, source: crate::model::ModelError },
    #[error("{file}: {source}")]
    Collision { file: String, source: crate::collision::CollisionError },
}

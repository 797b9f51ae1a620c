//! The pipeline as a library: a [`Cell`] (robot, structure, collision world, vibration model
//! and every setting), the stages called on it (optimise, order, select and plan, replan, the
//! whole study), and the documents they produce ([`Library`], [`Plan`], [`StudyResults`]),
//! each read and written here. The command line, the Python package and any other program are
//! doors onto these calls.

mod cell;
pub mod columnar;
mod error;
mod library;
mod plan;
mod shard;
mod study;
mod sweep;
mod timing;

pub use cell::{Cell, CheckResult, OptimizeRequest, PlanRequest};
pub use error::Error;
pub use library::{at_omega, has_omega, Library, LibraryCollision, LibraryOptimize, LibrarySettings, LibraryTiming, LibraryVibration};
pub use shard::{HoleRange, HoleSelection};
pub use plan::{
    ordered, problems, selector, trajectory_csv, unique_ids, visit_order, InvalidAt, Plan, PlanMetrics, PlanSegment, PlanSettingsRecord, ReplanInfo, SegmentFailureDoc,
    SegmentStatus, SelectedConfiguration, SkippedHole, StationVisit, NO_CONFIGURATION,
};
pub use study::{band_library_file, library_file, render_band_table, render_pose_errors, render_table, BandTable, summary, Comparison, Observer, Outputs, Quiet, ReplanSummary, Software, StageTime, Study, StudyResults, StudySettings, TableRow, TourMetrics};
pub use sweep::{lambda_label, objective_parts, parse_lambdas, render_lambda_sweep, LambdaPoint, LambdaSweep};
pub use timing::{timed_csv, HoleTiming, PlanTiming};

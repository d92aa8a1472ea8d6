//! # hfdem — 3D hydraulic fracturing by the coupled hydro-mechanical FDEM
//!
//! The facade of the workspace: it re-exports the physics and support crates under short names and
//! owns the run driver ([`run`]) that connects a scene (`hfdem-scene`), a model (`hfdem-coupling`)
//! and the output writers (`hfdem-io`). The `hfdem` binary is a thin command line over it.
//!
//! It owns no physics. Downstream users who want one module take that crate alone
//! (`hfdem-mech`, `hfdem-mesh`, …); users who want whole runs take this one.
//!
//! ```no_run
//! let summary = hfdem::run::run_scene_file("cases/demos/default.ron".as_ref(), &hfdem::run::RunOptions::default()).unwrap();
//! println!("{} steps", summary.steps);
//! ```

pub use hfdem_analytic as analytic;
pub use hfdem_contact as contact;
pub use hfdem_coupling as coupling;
pub use hfdem_fracflow as fracflow;
pub use hfdem_io as io;
pub use hfdem_joint as joint;
pub use hfdem_mech as mech;
pub use hfdem_mesh as mesh;
pub use hfdem_porous as porous;
pub use hfdem_report as report;
pub use hfdem_scene as scene;

pub mod checkpoint;
pub mod folder;
pub mod fuzzing;
mod grids;
pub mod progress;
pub mod record;
pub mod run;
pub mod schedule;
mod summary;

/// An error and its causes on one line, each cause once: the library errors already name their
/// source in their own message ("{path}: {source}"), so a plain chain would print it twice. What
/// the command line and the Python package show.
pub fn error_message(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !out.contains(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
        cause = c.source();
    }
    out
}

/// The built-in default scene (`cases/demos/default.ron`), run by `hfdem run` with no argument.
pub const DEFAULT_SCENE: &str = include_str!("../cases/demos/default.ron");

//! # hfdem-scene — the RON scene file
//!
//! This crate owns the user's description of a run: the [`Scene`] schema (version 1), its parsing
//! with errors that give file, line, column and what is allowed ([`SceneError`]), the checks that
//! need the mesh (named regions and surfaces exist), and [`build`], which turns a scene into an
//! `hfdem-coupling` [`ModelConfig`] over a mesh. Every field, unit and default is documented in
//! `docs/scene.md`.
//!
//! It does not run anything or write output files; the `hfdem` crate drives the run.
//!
//! ```
//! let text = r#"Scene(
//!     mesh: Box(cells: (2, 2, 2)),
//!     materials: [Material(region: "*", density: 2700, young: 20e9, poisson: 0.25)],
//!     boundary: [Fixed(on: "zmin", axes: "xyz")],
//!     time: Time(steps: 10),
//! )"#;
//! let scene = hfdem_scene::parse(text, "inline.ron").unwrap();
//! let built = hfdem_scene::build(&scene, text, std::path::Path::new("inline.ron")).unwrap();
//! assert_eq!(built.mesh.tets.len(), 48);
//! ```

mod build;
mod finite;
mod limits;
mod schema;
mod spans;

pub use build::{Built, build, build_within, load_mesh};
pub use limits::{BYTES_PER_ELEMENT, Limits, MAX_OUTPUTS, MAX_ROWS, MAX_STEPS, memory_bytes};
pub use schema::*;

use std::path::PathBuf;

/// Errors in a scene: which file, where in it, what is wrong and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read scene file {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}:{line}:{col}: {message}")]
    Syntax {
        path: PathBuf,
        line: usize,
        col: usize,
        message: String,
    },
    #[error("{path}:{line}:{col}: {message}")]
    Invalid {
        path: PathBuf,
        line: usize,
        col: usize,
        message: String,
    },
    #[error("{path}: mesh: {source}")]
    Mesh {
        path: PathBuf,
        #[source]
        source: hfdem_mesh::MeshError,
    },
    #[error("{path}: {source}")]
    Model {
        path: PathBuf,
        #[source]
        source: hfdem_coupling::CouplingError,
    },
}

/// The parser's message, with what to write where it is terse.
fn syntax_message(code: &ron::Error) -> String {
    match code {
        ron::Error::ExpectedFloat => {
            "expected a number here (written without quotes, e.g. 50e9)".into()
        }
        ron::Error::ExpectedInteger => "expected a whole number here (e.g. 10)".into(),
        ron::Error::IntegerOutOfBounds => {
            "this whole number is out of range (negative where a count is asked, or too large)"
                .into()
        }
        other => other.to_string(),
    }
}

/// Parses scene text; `path` names the file in error messages.
pub fn parse(text: &str, path: impl Into<PathBuf>) -> Result<Scene, SceneError> {
    let path = path.into();
    let options = ron::Options::default().with_default_extension(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    );
    // a byte-order mark, as some editors save, is not part of the scene
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let scene: Scene = options.from_str(text).map_err(|e| SceneError::Syntax {
        path: path.clone(),
        line: e.span.start.line,
        col: e.span.start.col,
        message: syntax_message(&e.code),
    })?;
    if scene.version != 1 {
        let (line, col) = spans::locate_path(text, "version");
        return Err(SceneError::Invalid {
            path,
            line,
            col,
            message: format!(
                "scene version {} is not supported (this hfdem reads version 1)",
                scene.version
            ),
        });
    }
    Ok(scene)
}

/// Reads and parses a scene file.
pub fn read(path: impl AsRef<std::path::Path>) -> Result<Scene, SceneError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path)
}

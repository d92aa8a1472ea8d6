//! What a scene may ask of the machine it runs on. A scene whose mesh, step count, output count or
//! series length passes a limit is refused before anything is built or written, with the figure,
//! the limit and the command-line option that raises it; the limits are the run's, not the scene's, so a scene
//! file means the same on every machine.

/// Bytes a tetrahedron of a jointed model takes, all modules together (nodes, elements, joints,
/// integrator; measured ≈ 2.5 kB moved per step, the mesh and the fluid besides): the memory
/// limit's unit.
pub const BYTES_PER_ELEMENT: u64 = 4096;

/// The default step limit: 10⁸ steps, days of wall time at any mesh size worth running.
pub const MAX_STEPS: u64 = 100_000_000;

/// The default output limit: snapshots (each a VTU of the whole mesh) a run may write.
pub const MAX_OUTPUTS: u64 = 5_000;

/// The default limit on the rows of a run's time series (kept in memory, ≈ 200 B each, and in its
/// checkpoint): 10⁶.
pub const MAX_ROWS: u64 = 1_000_000;

/// Limits on the size of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Tetrahedra of the mesh (`--max-elements`).
    pub max_elements: u64,
    /// Steps of the run (`--max-steps`).
    pub max_steps: u64,
    /// Snapshots the run writes (`--max-outputs`).
    pub max_outputs: u64,
    /// Rows of its time series (`--max-rows`).
    pub max_rows: u64,
}

impl Default for Limits {
    /// The limits of this machine: as many tetrahedra as its memory holds at
    /// [`BYTES_PER_ELEMENT`] each, [`MAX_STEPS`], [`MAX_OUTPUTS`] and [`MAX_ROWS`].
    fn default() -> Self {
        Limits {
            max_elements: memory_bytes() / BYTES_PER_ELEMENT,
            max_steps: MAX_STEPS,
            max_outputs: MAX_OUTPUTS,
            max_rows: MAX_ROWS,
        }
    }
}

/// The machine's memory (bytes): `MemTotal` of `/proc/meminfo`, else 16 GiB.
pub fn memory_bytes() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find_map(|l| l.strip_prefix("MemTotal:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map_or(16 << 30, |kib| kib * 1024)
}

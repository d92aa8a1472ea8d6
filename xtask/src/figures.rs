//! `cargo xtask figures`: the README's pictures, regenerated. Runs the default scene and the
//! network demo into `target/figures/`, writes their reports (`hfdem report`), and copies the
//! report figures the README shows into `docs/img/`. One command, so that the pictures are
//! always what the current code draws.

use std::path::Path;

use anyhow::{Context, Result};

/// (scene file, or the built-in default scene; output folder; figures copied as
/// `docs/img/PREFIX-NAME.png`).
const RUNS: [(Option<&str>, &str, &str, &[&str]); 2] = [
    (None, "default", "default", &["cracks", "events"]),
    (
        Some("cases/demos/network.ron"),
        "network",
        "network",
        &["cracks", "pressure"],
    ),
];

pub fn figures(root: &Path) -> Result<()> {
    let img = root.join("docs").join("img");
    for (scene, dir, prefix, names) in RUNS {
        let out = root.join("target").join("figures").join(dir);
        let opts = hfdem::run::RunOptions {
            output_dir: Some(out.clone()),
            quiet: true,
            force: true,
            ..Default::default()
        };
        eprintln!(
            "running {} into {}",
            scene.unwrap_or("the default scene"),
            out.display()
        );
        let summary = match scene {
            Some(s) => hfdem::run::run_scene_file(&root.join(s), &opts),
            None => hfdem::run::run_scene_text(
                hfdem::DEFAULT_SCENE,
                Path::new("<built-in default scene>"),
                &opts,
            ),
        }
        .with_context(|| format!("the run of {}", scene.unwrap_or("the default scene")))?;
        eprintln!("  {} steps in {:.1} s", summary.steps, summary.wall_s);
        let r = hfdem::report::write_report(&out, &hfdem::report::Options::default())?;
        for name in names {
            let from = out.join("report").join(format!("{name}.png"));
            let to = img.join(format!("{prefix}-{name}.png"));
            std::fs::copy(&from, &to)
                .with_context(|| format!("cannot copy {} to {}", from.display(), to.display()))?;
            eprintln!("  {}", to.display());
        }
        eprintln!("  report: {}", r.html.display());
    }
    Ok(())
}

//! Replays the committed fuzz corpus (`fuzz/corpus/`) through the fuzz entry points on stable:
//! every input the fuzzers kept, and every crash they found once fixed, must parse or be refused
//! without a panic.

use std::path::Path;

fn replay(target: &str, run: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("corpus folder") {
        let path = e.expect("entry").path();
        let bytes = std::fs::read(&path).expect("corpus file");
        let r = std::panic::catch_unwind(|| run(&bytes));
        assert!(r.is_ok(), "{} panics", path.display());
        n += 1;
    }
    assert!(n >= 3, "{target}: only {n} corpus files");
}

#[test]
fn the_scene_corpus_parses_or_is_refused_without_a_panic() {
    replay("scene", hfdem::fuzzing::scene);
}

#[test]
fn the_gmsh_corpus_parses_or_is_refused_without_a_panic() {
    replay("gmsh", hfdem::fuzzing::gmsh);
}

#[test]
fn the_checkpoint_corpus_decodes_or_is_refused_without_a_panic() {
    replay("checkpoint", hfdem::fuzzing::checkpoint);
}

//! SVG to PNG (resvg), for papers and slides: the figures' text in the system's sans-serif face.

use std::sync::OnceLock;

use resvg::usvg;

/// Font families tried, in order, for SVG's generic `sans-serif` when fontdb's default (Arial)
/// is not installed.
const SANS: [&str; 5] = [
    "Arial",
    "DejaVu Sans",
    "Liberation Sans",
    "Noto Sans",
    "FreeSans",
];

fn resolver() -> &'static usvg::FontdbResolver {
    static R: OnceLock<usvg::FontdbResolver> = OnceLock::new();
    R.get_or_init(|| {
        usvg::FontdbResolver::new(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_system_fonts();
            let has = |name: &str| {
                db.faces()
                    .any(|f| f.families.iter().any(|(n, _)| n == name))
            };
            if let Some(name) = SANS.iter().find(|n| has(n)) {
                let name = name.to_string();
                db.set_sans_serif_family(name);
            }
            db
        })
    })
}

/// Whether the system has a font the PNG's text can be drawn in.
pub fn has_fonts() -> bool {
    let mut db = usvg::fontdb::Database::new();
    db.load_system_fonts();
    !db.is_empty()
}

/// Renders an SVG document to PNG bytes at `scale` × its size.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>, String> {
    let resolvers = usvg::Resolvers {
        font: resolver(),
        ..usvg::Resolvers::default()
    };
    let tree = usvg::Tree::from_str(svg, &usvg::Options::default(), &resolvers)
        .map_err(|e| format!("SVG: {e}"))?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * scale).ceil() as u32,
        (size.height() * scale).ceil() as u32,
    );
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w.max(1), h.max(1))
        .ok_or_else(|| format!("a {w} × {h} image cannot be made"))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| format!("PNG: {e}"))
}

//! The page and its scripts, embedded in the binary so that `vsamesh view` works offline from
//! a single executable. three.js is vendored from its npm package (version and license in
//! `web/vendor/three/`).

/// `/` (the page).
pub const INDEX_HTML: &str = include_str!("../../web/index.html");

/// A static file by its path under `/static/`: bytes and content type.
pub fn get(path: &str) -> Option<(&'static [u8], &'static str)> {
    const JS: &str = "text/javascript; charset=utf-8";
    Some(match path {
        "app.js" => (include_bytes!("../../web/app.js"), JS),
        "style.css" => (
            include_bytes!("../../web/style.css"),
            "text/css; charset=utf-8",
        ),
        "vendor/three/three.module.min.js" => (
            include_bytes!("../../web/vendor/three/three.module.min.js"),
            JS,
        ),
        "vendor/three/three.core.min.js" => (
            include_bytes!("../../web/vendor/three/three.core.min.js"),
            JS,
        ),
        "vendor/three/OrbitControls.js" => (
            include_bytes!("../../web/vendor/three/OrbitControls.js"),
            JS,
        ),
        "vendor/three/LICENSE" => (
            include_bytes!("../../web/vendor/three/LICENSE"),
            "text/plain; charset=utf-8",
        ),
        _ => return None,
    })
}

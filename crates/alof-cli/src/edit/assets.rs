//! The page, embedded in the binary (no CDN, no network): HTML, CSS and two scripts written
//! for this project (`gl.js`: WebGL helpers and the 3D view; `editor.js`: the UV view, the
//! tools and the API calls).

/// `index.html`.
pub const INDEX_HTML: &str = include_str!("../../assets/editor/index.html");
/// `editor.css`.
pub const EDITOR_CSS: &str = include_str!("../../assets/editor/editor.css");
/// `editor.js`.
pub const EDITOR_JS: &str = include_str!("../../assets/editor/editor.js");
/// `gl.js`.
pub const GL_JS: &str = include_str!("../../assets/editor/gl.js");

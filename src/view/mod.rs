//! The 3-D view of a simulation: one self-contained HTML page (`kanegen simulate SCENARIO
//! --view`) with the trajectory embedded and the bodies drawn in 3-D by three.js (vendored
//! in `vendor/`, embedded in the page), so it opens from the file system with no server
//! and no network.
//!
//! The scene comes from the model file. Every pose is computed here, by the numeric
//! solver's kinematics ([`crate::generic::GenericModel`]) at the recorded coordinates of
//! each shown sample; the page only places what it is given:
//!
//! - a rigid body is a box of its inertia (the uniform box with the same principal moments
//!   about its centre of mass), a sphere when it is a point mass, or its `visual:`;
//! - a beam is its deformed centre line, sampled at [`BEAM_SAMPLES`] material points;
//! - an absorber is its particle on the slider from its attachment point;
//! - joints are small markers at their child frames, named points bright dots (drawn over
//!   everything), impulses and loads arrows while they act.
//!
//! Small deflections are scaled for the picture: the modal coordinates of the beams and
//! the strokes of the absorbers are multiplied by factors (chosen so the largest
//! deflection is about a seventh of its beam's length and the largest stroke a twentieth
//! of the scene, never below 1; or given), before the kinematics, so that bodies mounted
//! on a beam follow its exaggerated shape. The page states the factors.

mod scene;

pub use scene::{BEAM_SAMPLES, Scene, ViewOptions};

use crate::sim::run::Trajectory;
use crate::sim::scenario::Scenario;

/// three.js, embedded in every page (see `vendor/README.md`).
const THREE: &str = include_str!("vendor/three-0.170.0.module.min.js");
/// The page's own script (reads the embedded scene, builds and animates it).
const SCRIPT: &str = include_str!("page.js");
/// The page's layout and colours.
const STYLE: &str = include_str!("page.css");

/// The HTML page of the run `traj` of `sc` (recorded with
/// [`crate::sim::run::run_recording`]).
pub fn page(sc: &Scenario, traj: &Trajectory, opts: &ViewOptions) -> Result<String, String> {
    let scene = Scene::build(sc, traj, opts)?;
    Ok(html(&scene))
}

/// The page of a scene.
pub fn html(scene: &Scene) -> String {
    let data = script_safe(&scene.to_json().to_string());
    let title = escape(&scene.title);
    let three = script_safe(THREE);
    format!(
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta name=\"generator\" content=\"kanegen {version}\">\n\
         <title>{title}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n\
         <div id=\"view\"></div>\n<div id=\"panel\"></div>\n\
         <script type=\"application/json\" id=\"kanegen-scene\">{data}</script>\n\
         <script type=\"text/plain\" id=\"three-module\">{three}</script>\n\
         <script>\n{BOOT}</script>\n<script type=\"module\">\n{SCRIPT}</script>\n\
         </body>\n</html>\n",
        version = env!("CARGO_PKG_VERSION"),
    )
}

/// Makes the embedded three.js importable as `three`: a module from the text of its
/// script element, through an import map written before any module loads.
const BOOT: &str = "{\n  const text = document.getElementById('three-module').textContent;\n  \
const url = URL.createObjectURL(new Blob([text], {type: 'text/javascript'}));\n  \
const map = document.createElement('script');\n  map.type = 'importmap';\n  \
map.textContent = JSON.stringify({imports: {three: url}});\n  \
document.currentScript.after(map);\n}\n";

/// Text that may stand inside a `<script>` element: no `</` (which could close it).
fn script_safe(text: &str) -> String {
    text.replace("</", "<\\/")
}

/// HTML-escaped text.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_text_cannot_close_its_script_element() {
        assert_eq!(script_safe("a</script>b"), "a<\\/script>b");
        assert!(!script_safe(THREE).contains("</script"));
        assert_eq!(escape("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
    }
}

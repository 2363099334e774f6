//! The 3-D view (`kanegen simulate --view`): the page's embedded scene against the CSV,
//! and the page in a real browser (headless Chromium): the scene is drawn, without errors,
//! and a named point's marker is at the pixel the CSV's position projects to, at two
//! times.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use crate::support::{kanegen, tool};

/// The scene embedded in a page.
fn scene_of(html: &str) -> Value {
    let start = html
        .find("id=\"kanegen-scene\">")
        .expect("the page embeds its scene")
        + "id=\"kanegen-scene\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end].replace("<\\/", "</")).unwrap()
}

/// The columns of a CSV file by name.
fn csv_columns(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|s| s.trim_matches('"').to_string())
        .collect();
    let mut cols = vec![Vec::new(); names.len()];
    for l in lines {
        for (c, x) in l.split(',').enumerate() {
            cols[c].push(x.parse().unwrap());
        }
    }
    (names, cols)
}

/// A run with its view: the scenario file, the folder the outputs went to.
fn simulate_with_view(scenario: &Path, out: &Path, extra: &[&str]) -> (Value, PathBuf, PathBuf) {
    let mut args = vec![
        "simulate",
        scenario.to_str().unwrap(),
        "--view",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = kanegen(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: Value = serde_json::from_slice(&o.stdout).unwrap();
    let html = PathBuf::from(report["view"]["html"].as_str().unwrap());
    let csv = PathBuf::from(report["csv"].as_str().unwrap());
    (report, html, csv)
}

/// A scenario of System A that moves: the arm turns, the beam is hit at 1 s.
const SWING: &str = "\
model: bian2017
driven:
  q1: 0.8*t
  q2: 0.3*sin(2*t)
events:
  - at: 1
    impulse: {point: tip, frame: link2, direction: [0, 1, 0], magnitude: 0.05}
duration: 2
output_step: 0.01
integrator: {method: dopri5, rtol: 1e-9, atol: 1e-12}
outputs: [u1, s, tip.x, tip.y]
plot: [u1, s]
";

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kanegen-view-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The page is one file: no script, style or image is fetched, three.js is embedded, and
/// the shown positions of the named point are the CSV's (at exaggeration 1), with the
/// beam's last sample on the tip.
#[test]
fn the_page_embeds_everything_and_the_csv_positions() {
    let dir = temp_dir("embed");
    let sc = dir.join("swing.yaml");
    std::fs::write(&sc, SWING).unwrap();
    let (report, html, csv) = simulate_with_view(&sc, &dir, &["--exaggerate", "1"]);
    let text = std::fs::read_to_string(&html).unwrap();
    for outside in [
        "<script src",
        "<link",
        "src=\"http",
        "href=\"http",
        "url(http",
        "@import",
    ] {
        assert!(
            !text.contains(outside),
            "the page refers outside: {outside}"
        );
    }
    assert!(text.contains("Copyright 2010-2024 Three.js Authors"));
    let s = scene_of(&text);
    assert_eq!(report["view"]["exaggeration"]["beams"], 1.0);
    assert_eq!(s["bodies"].as_array().unwrap().len(), 2);
    assert_eq!(s["beams"].as_array().unwrap().len(), 1);
    assert_eq!(s["absorbers"].as_array().unwrap().len(), 1);
    assert_eq!(s["joints"].as_array().unwrap().len(), 2);
    assert_eq!(s["arrows"][0]["kind"], "impulse");
    let (names, cols) = csv_columns(&csv);
    let col = |n: &str| &cols[names.iter().position(|x| x == n).unwrap()];
    let (t, x, y) = (col("t"), col("tip.x"), col("tip.y"));
    let times: Vec<f64> = s["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(times.len(), t.len());
    // Frame layout: 2 bodies × 7, the beam's samples × 3, the absorber's 6, the point's 3.
    let samples = s["beams"][0]["samples"].as_u64().unwrap() as usize;
    let (beam, point) = (14, 14 + 3 * samples + 6);
    let frames = s["frames"].as_array().unwrap();
    let mut worst = 0.0f64;
    for (k, f) in frames.iter().enumerate() {
        let f: Vec<f64> = f
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!((times[k] - t[k]).abs() < 1e-12);
        worst = worst
            .max((f[point] - x[k]).abs())
            .max((f[point + 1] - y[k]).abs());
        let last = beam + 3 * (samples - 1);
        for a in 0..3 {
            assert!(
                (f[last + a] - f[point + a]).abs() < 1e-4,
                "the beam ends at its tip"
            );
        }
    }
    assert!(worst < 2e-5, "shown tip against the CSV: {worst:e}");
    // A factor must be positive; it needs --view.
    for bad in ["0", "-2", "nan"] {
        let o = kanegen(&[
            "simulate",
            sc.to_str().unwrap(),
            "--view",
            "--out",
            dir.to_str().unwrap(),
            "--exaggerate",
            bad,
        ]);
        assert!(!o.status.success());
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("the factor must be a positive number"),
            "{bad}"
        );
    }
    let o = kanegen(&["simulate", sc.to_str().unwrap(), "--exaggerate", "2"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "--exaggerate without --view is a usage error"
    );
    // Without a factor, the small deflection is drawn larger, and the page says so.
    let (report, _, _) = simulate_with_view(&sc, &dir, &[]);
    let beams = report["view"]["exaggeration"]["beams"].as_f64().unwrap();
    assert!(beams > 1.0, "default factor {beams}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs headless Chromium on `url` with a window of 1100 × 700 and `args`; its stdout and
/// stderr.
fn chromium(exe: &Path, url: &str, args: &[&str]) -> (Vec<u8>, String) {
    let profile = tempdir_for_profile();
    let out = Command::new(exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
            "--window-size=1100,700",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(url)
        .output()
        .expect("chromium runs");
    std::fs::remove_dir_all(&profile).ok();
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        out.stdout,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tempdir_for_profile() -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "kanegen-chromium-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The page's status after it has drawn (the `data-` attributes of its body), and what it
/// wrote to the console besides the software renderer's notes.
fn status(exe: &Path, url: &str) -> Value {
    let (dom, log) = chromium(
        exe,
        url,
        &["--dump-dom", "--enable-logging=stderr", "--v=0"],
    );
    let dom = String::from_utf8(dom).unwrap();
    let console: Vec<&str> = (log.lines())
        .filter(|l| l.contains(":CONSOLE") && !l.contains("GL Driver Message"))
        .collect();
    let body = &dom[dom.find("<body").expect("a body")..];
    let body = &body[..body.find('>').unwrap()];
    let attr = |name: &str| -> Option<String> {
        let key = format!("data-{name}=\"");
        let i = body.find(&key)? + key.len();
        let v = &body[i..i + body[i..].find('"')?];
        Some(v.replace("&quot;", "\"").replace("&amp;", "&"))
    };
    let parse = |name: &str| attr(name).map(|v| serde_json::from_str::<Value>(&v).unwrap());
    serde_json::json!({
        "drawn": parse("drawn"),
        "errors": parse("errors"),
        "canvas": parse("canvas"),
        "frame": parse("frame"),
        "console": console,
    })
}

/// The screenshot of `url`: width, height, RGBA pixels.
fn screenshot(exe: &Path, url: &str) -> (usize, usize, Vec<u8>) {
    let dir = tempdir_for_profile();
    let png = dir.join("shot.png");
    chromium(exe, url, &[&format!("--screenshot={}", png.display())]);
    let decoder = png::Decoder::new(std::fs::File::open(&png).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let (w, h) = (info.width as usize, info.height as usize);
    let rgba: Vec<u8> = match info.color_type {
        png::ColorType::Rgba => buf[..w * h * 4].to_vec(),
        png::ColorType::Rgb => buf[..w * h * 3]
            .chunks(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    (w, h, rgba)
}

/// The centre of the pure magenta pixels (the first named point's marker) in the
/// rectangle `w × h` at the top left, and how many there are.
fn magenta(img: &(usize, usize, Vec<u8>), w: usize, h: usize) -> ([f64; 2], usize) {
    let (iw, _, px) = img;
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for y in 0..h {
        for x in 0..w {
            let p = &px[4 * (y * iw + x)..4 * (y * iw + x) + 3];
            if p[0] > 200 && p[1] < 70 && p[2] > 200 {
                sx += x as f64 + 0.5;
                sy += y as f64 + 0.5;
                n += 1;
            }
        }
    }
    ([sx / n.max(1) as f64, sy / n.max(1) as f64], n)
}

/// The pixel where a pinhole camera (three.js's perspective camera: position, target, up,
/// vertical field of view) puts the ground point `p` on a `w × h` canvas.
fn project(camera: &Value, p: [f64; 3], w: f64, h: f64) -> [f64; 2] {
    let v = |k: &str| -> [f64; 3] { std::array::from_fn(|i| camera[k][i].as_f64().unwrap()) };
    let (c, t, up) = (v("position"), v("target"), v("up"));
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let unit = |a: [f64; 3]| {
        let n = dot(a, a).sqrt();
        a.map(|x| x / n)
    };
    let f = unit(sub(t, c));
    let r = unit(cross(f, up));
    let u = cross(r, f);
    let d = sub(p, c);
    let tan = (camera["fov"].as_f64().unwrap().to_radians() / 2.0).tan();
    let (x, y, z) = (dot(d, r), dot(d, u), dot(d, f));
    let ndc = [x / (z * tan * (w / h)), y / (z * tan)];
    [(ndc[0] + 1.0) / 2.0 * w, (1.0 - ndc[1]) / 2.0 * h]
}

/// Renders the view at `times` in the browser and checks that every body is drawn
/// without errors and that the first named point's marker sits where the CSV's position
/// (columns `cols`, a missing one 0) projects to; the marker's pixel at each time.
fn check_in_browser(
    exe: &Path,
    html: &Path,
    csv: &Path,
    cols: [&str; 3],
    times: &[f64],
) -> Vec<[f64; 2]> {
    let (w, h) = (800usize, 600usize);
    let text = std::fs::read_to_string(html).unwrap();
    let scene = scene_of(&text);
    let (names, columns) = csv_columns(csv);
    let col = |n: &str| names.iter().position(|x| x == n).map(|i| &columns[i]);
    let t = col("t").unwrap();
    let mut seen = Vec::new();
    for &time in times {
        let url = format!("file://{}#t={time}&size={w}x{h}", html.display());
        let st = status(exe, &url);
        assert_eq!(
            st["errors"],
            Value::Null,
            "errors in the page: {}",
            st["errors"]
        );
        let drawn = &st["drawn"];
        assert!(drawn.is_object(), "the page did not finish drawing: {st}");
        let rigid = (scene["bodies"].as_array().unwrap().iter())
            .filter(|b| b["shape"] != "none")
            .count();
        assert_eq!(drawn["bodies"], rigid as u64);
        assert_eq!(
            drawn["beams"],
            scene["beams"].as_array().unwrap().len() as u64
        );
        assert_eq!(
            drawn["absorbers"],
            scene["absorbers"].as_array().unwrap().len() as u64
        );
        assert_eq!(
            drawn["points"],
            scene["points"].as_array().unwrap().len() as u64
        );
        assert_eq!(st["canvas"], serde_json::json!([0, 0, w, h]));
        let img = screenshot(exe, &url);
        // Something is drawn: bright pixels of the bodies (the background and the grid
        // are dark).
        let (iw, _, px) = &img;
        let bright = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                px[4 * (y * iw + x)..4 * (y * iw + x) + 3]
                    .iter()
                    .any(|&c| c > 110)
            })
            .count();
        assert!(bright > 400, "only {bright} bright pixels at t = {time}");
        let (at, n) = magenta(&img, w, h);
        assert!(
            n > 10,
            "the point's marker is not seen at t = {time} ({n} pixels)"
        );
        let k = t
            .iter()
            .position(|&s| (s - time).abs() < 1e-9)
            .expect("a sample at that time");
        let p: [f64; 3] = std::array::from_fn(|i| col(cols[i]).map_or(0.0, |c| c[k]));
        let want = project(&scene["camera"], p, w as f64, h as f64);
        let off = ((at[0] - want[0]).powi(2) + (at[1] - want[1]).powi(2)).sqrt();
        eprintln!("t = {time}: marker {n} px at {at:?}, predicted {want:?}, off by {off:.2} px");
        assert!(
            off < 1.5,
            "t = {time}: marker at {at:?}, the CSV's position projects to {want:?}"
        );
        seen.push(at);
    }
    seen
}

/// System A's impact study and System B's six-dimensional collision, the shipped studies,
/// in headless Chromium: drawn, and the tip (the end point) where the CSV says.
#[test]
fn the_shipped_studies_are_drawn_and_follow_the_csv_in_a_browser() {
    let Some(exe) = tool("KANEGEN_CHROMIUM", "chromium") else {
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("browser");
    let (_, html, csv) = simulate_with_view(
        &root.join("scenarios/bian2017_impact_absorber.yaml"),
        &dir,
        &["--exaggerate", "1"],
    );
    let a = check_in_browser(
        &exe,
        &html,
        &csv,
        ["tip.x", "tip.y", "tip.z"],
        &[10.0, 30.0],
    );
    let moved = ((a[0][0] - a[1][0]).powi(2) + (a[0][1] - a[1][1]).powi(2)).sqrt();
    assert!(moved > 20.0, "the tip moved {moved} px from 10 s to 30 s");
    // Opened without a time, the page plays: after 3 s (the browser's virtual time) it
    // shows a later sample.
    let url = format!("file://{}", html.display());
    let (dom, _) = chromium(&exe, &url, &["--virtual-time-budget=3000", "--dump-dom"]);
    let dom = String::from_utf8(dom).unwrap();
    let frame: usize = (dom.split("data-frame=\"").nth(1))
        .and_then(|r| r.split('"').next())
        .and_then(|f| f.parse().ok())
        .expect("the page's frame");
    assert!(frame > 10, "the page did not play: frame {frame}");
    let (_, html, csv) = simulate_with_view(
        &root.join("scenarios/soft_capture_6d_c1.yaml"),
        &dir,
        &["--exaggerate", "1"],
    );
    check_in_browser(&exe, &html, &csv, ["end.x", "end.y", "end.z"], &[0.0, 40.0]);
    std::fs::remove_dir_all(&dir).ok();
}

/// A model of every kind of thing the view draws (a free base, a beam carrying an absorber
/// and a body on a joint at its tip, named points, an impulse, a load), with `visual:`
/// entries: drawn without errors, the tool's point where the CSV says.
const FLOATING_ARM: &str = "\
parameters: {L: 1.2, F: 0}
inputs: [push]
bodies:
  - name: base
    mass: 50
    inertia: [5, 6, 7]
    visual: {shape: cylinder, radius: 0.3, length: 0.4, axis: z, colour: \"#808890\"}
  - name: arm
    beam: {length: L, mass: 2, EI: 40, axis: x, deflection: y, modes: 2, coordinates: [u1, u2]}
    visual: {radius: 0.02, colour: orange}
  - name: tool
    mass: 0.5
    com: [0.1, 0, 0]
    inertia: [0.001, 0.002, 0.002]
    visual: {shape: sphere, radius: 0.05, at: [0.1, 0, 0], colour: red}
joints:
  - {name: float, kind: free, parent: ground, child: base, coordinates: [x, y, z, a, b, c]}
  - {name: shoulder, kind: revolute, parent: base, child: arm, origin: [0.3, 0, 0], axis: z, coordinate: th}
  - {name: wrist, kind: revolute, parent: arm, child: tool, at: L, axis: z, coordinate: ph}
absorbers:
  - {name: damper, body: arm, at: L/2, mass: 0.1, coordinate: s, spring: 20, damper: 0.5}
forces:
  - {body: tool, at: [0.1, 0, 0], force: [0, push, 0]}
points:
  - {name: end, body: tool, at: [0.2, 0, 0]}
  - {name: mid, body: arm, at: L/2}
";

const FLOATING_ARM_RUN: &str = "\
model: MODEL
initial: {th_d: 0.5}
events:
  - at: 0.2
    impulse: {point: mid, frame: arm, direction: [0, 1, 0], magnitude: 0.3}
  - {at: 0.5, duration: 0.1, load: {push: 5}}
duration: 1
output_step: 0.01
integrator: {method: dopri5, rtol: 1e-9, atol: 1e-12}
outputs: [end.x, end.y, end.z, u1, s]
plot: [u1, s]
";

#[test]
fn a_free_base_with_a_beam_an_absorber_and_visuals_is_drawn_without_errors() {
    let dir = temp_dir("floating");
    let model = dir.join("floating_arm.yaml");
    std::fs::write(&model, FLOATING_ARM).unwrap();
    let sc = dir.join("floating_arm_run.yaml");
    std::fs::write(
        &sc,
        FLOATING_ARM_RUN.replace("MODEL", model.to_str().unwrap()),
    )
    .unwrap();
    let (_, html, csv) = simulate_with_view(&sc, &dir, &["--exaggerate", "1"]);
    let s = scene_of(&std::fs::read_to_string(&html).unwrap());
    let shapes: Vec<&str> = (s["bodies"].as_array().unwrap().iter())
        .map(|b| b["shape"].as_str().unwrap())
        .collect();
    assert_eq!(shapes, ["cylinder", "none", "sphere"]);
    assert_eq!(s["bodies"][0]["colour"], "#808890");
    assert_eq!(s["beams"][0]["colour"], "#e09030");
    assert_eq!(s["beams"][0]["radius"], 0.02);
    assert_eq!(s["loads"]["count"], 1);
    assert_eq!(s["arrows"].as_array().unwrap().len(), 1);
    let Some(exe) = tool("KANEGEN_CHROMIUM", "chromium") else {
        return;
    };
    check_in_browser(&exe, &html, &csv, ["end.x", "end.y", "end.z"], &[0.55, 0.9]);
    std::fs::remove_dir_all(&dir).ok();
}

//! The scene of a view: the drawn bodies with their sizes and colours, the camera, and
//! per shown sample the poses of the bodies, the beams' centre lines, the absorbers, the
//! named points and the arrows, all in ground coordinates.

use kanegen_frontend::model::{Location, ModelSpec, Point, VisualShape};
use nalgebra::{Matrix3, SymmetricEigen};
use serde_json::{Value, json};

use crate::generic::GenericModel;
use crate::sim::run::Trajectory;
use crate::sim::scenario::{Event, Scenario};

/// Material points drawn along each beam (segments: one fewer).
pub const BEAM_SAMPLES: usize = 17;

/// Colours of the bodies, in turn.
const BODY_COLOURS: [[u8; 3]; 6] = [
    [0x5b, 0x7d, 0xb1],
    [0xc8, 0x82, 0x3c],
    [0x6e, 0xa0, 0x6e],
    [0x9a, 0x78, 0xb8],
    [0xb0, 0x5a, 0x5a],
    [0x80, 0x8a, 0x96],
];
/// Colour of the beams.
const BEAM_COLOUR: [u8; 3] = [0x4a, 0x90, 0xc8];
/// Colours of the named points, in turn: bright, unlit, drawn over everything (the first,
/// pure magenta, is the one the browser test finds).
const POINT_COLOURS: [[u8; 3]; 4] = [
    [0xff, 0x00, 0xff],
    [0x00, 0xe5, 0xff],
    [0xff, 0xea, 0x00],
    [0x76, 0xff, 0x03],
];

/// How a view is made.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    /// Factor on the beams' modal coordinates; `None`: chosen so the deflection shows.
    pub beams: Option<f64>,
    /// Factor on the absorbers' strokes; `None`: chosen so the stroke shows.
    pub absorbers: Option<f64>,
    /// At most this many samples are shown (every k-th sample, and the last).
    pub max_frames: usize,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            beams: None,
            absorbers: None,
            max_frames: 5000,
        }
    }
}

/// A drawn rigid body, in its body frame.
#[derive(Clone, Debug)]
struct BodyShape {
    name: String,
    /// `box` (edges), `cylinder` (radius, length, along y of its rotation), `sphere`
    /// (radius), `none`.
    shape: &'static str,
    size: Vec<f64>,
    /// Centre, body frame.
    at: [f64; 3],
    /// Orientation of the shape in the body frame (x, y, z, w).
    rotation: [f64; 4],
    colour: [u8; 3],
}

/// A scene ready to be written into a page.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The page's title.
    pub title: String,
    /// The scene's radius (half the diagonal of everything's bounding box).
    pub radius: f64,
    /// The factors on beam deflections and absorber strokes.
    pub exaggeration: (f64, f64),
    /// The times of the shown samples.
    pub t: Vec<f64>,
    /// The named points' positions at each shown sample (as exaggerated), ground frame.
    pub points: Vec<Vec<[f64; 3]>>,
    /// The camera: position, target, up, vertical field of view in degrees.
    pub camera: ([f64; 3], [f64; 3], [f64; 3], f64),
    doc: Value,
}

impl Scene {
    /// The scene of the run `traj` (with its recorded states) of `sc`.
    pub fn build(sc: &Scenario, traj: &Trajectory, opts: &ViewOptions) -> Result<Scene, String> {
        for f in [opts.beams, opts.absorbers].into_iter().flatten() {
            if !(f.is_finite() && f > 0.0) {
                return Err(format!(
                    "--exaggerate {f}: the factor must be a positive number"
                ));
            }
        }
        if traj.states.len() != traj.t.len() || traj.t.is_empty() {
            return Err("the run recorded no states to show (run it with run_recording)".into());
        }
        let mut spec = kanegen_frontend::model::load(sc.model.source(), sc.model.origin())
            .map_err(|e| format!("the view cannot read the model: {e}"))?;
        let n_user_points = spec.points.len();
        add_beam_samples(&mut spec);
        let mut g = GenericModel::new(&spec, &sc.params)?;
        let symbols = symbol_values(&spec, &sc.params);
        let ev = |e| spec.arena.eval(e, &symbols);
        let nb = spec.bodies.len() - 1;
        let beam_len: Vec<f64> = spec.beams.iter().map(|b| ev(b.length)).collect();

        // The shown samples.
        let n = traj.t.len();
        let stride = n.div_ceil(opts.max_frames.max(2)).max(1);
        let mut shown: Vec<usize> = (0..n).step_by(stride).collect();
        if shown.last() != Some(&(n - 1)) {
            shown.push(n - 1);
        }

        let modal: Vec<usize> = spec
            .beams
            .iter()
            .flat_map(|b| {
                let torsion = b.torsion.iter().flat_map(|t| t.coords.iter());
                b.coords.iter().chain(torsion).copied()
            })
            .collect();
        let strokes: Vec<usize> = spec.absorbers.iter().map(|a| a.coord).collect();
        let mut kin = Kinematics::new(&g, nb, spec.points.len());

        // The true extents and deflections, for the scale and the default factors.
        let mut bbox = BBox::default();
        let (mut defl, mut stroke) = (vec![0.0f64; spec.beams.len()], 0.0f64);
        for &k in &shown {
            let q = &traj.states[k];
            kin.at(&mut g, q);
            kin.extend(&mut bbox);
            for (bi, b) in spec.beams.iter().enumerate() {
                let body = b.body - 1;
                for s in 0..BEAM_SAMPLES {
                    let p = kin.points[n_user_points + bi * BEAM_SAMPLES + s];
                    let local = kin.local(body, p);
                    let x = beam_len[bi] * s as f64 / (BEAM_SAMPLES - 1) as f64;
                    let mut d = local;
                    d[b.axis] -= x;
                    defl[bi] = defl[bi].max(norm(d));
                }
            }
            for &c in &strokes {
                stroke = stroke.max(q[c].abs());
            }
        }
        let radius = bbox.radius().max(1e-9);
        let ratio = (defl.iter().zip(&beam_len))
            .map(|(d, l)| d / l)
            .fold(0.0, f64::max);
        let beams = opts
            .beams
            .unwrap_or_else(|| visible_factor(ratio, 1.0 / 7.0));
        let absorbers =
            (opts.absorbers).unwrap_or_else(|| visible_factor(stroke / radius, 1.0 / 20.0));

        // The shown samples, as exaggerated.
        let quantum = 10f64.powi((radius * 1e-5).log10().floor() as i32);
        let round = |x: f64| (x / quantum).round() * quantum;
        let round4 = |x: f64| (x * 1e5).round() / 1e5;
        // The loads' largest force over the run, for the arrows' lengths, and how long an
        // arrow stays after its load stops (a pulse of one sample would only blink).
        let n_loads = spec.loads.len();
        let dt = if shown.len() > 1 {
            traj.t[shown[1]] - traj.t[shown[0]]
        } else {
            0.0
        };
        let hold = (sc.duration / 50.0).max(3.0 * dt);
        let mut forces = Vec::with_capacity(shown.len());
        let mut f_max = 0.0f64;
        // The rates the loads' formulas see: the recorded speeds, or (a constrained model,
        // whose recorded speeds are the independent ones) zero.
        let zero_rates = vec![0.0; g.n_q()];
        let rates = |k: usize| -> &[f64] {
            match &traj.rates[k] {
                r if r.len() == zero_rates.len() => r,
                _ => &zero_rates,
            }
        };
        for &k in shown.iter().filter(|_| n_loads > 0) {
            let (q, u) = (&traj.states[k], rates(k));
            let f: Vec<[f64; 3]> = (g.load_arrows(traj.t[k], q, u, &traj.inputs[k]).into_iter())
                .map(|(_, f)| f)
                .collect();
            f_max = f
                .iter()
                .map(|&x| norm(x))
                .filter(|x| x.is_finite())
                .fold(f_max, f64::max);
            forces.push(f);
        }
        let mut last_on: Vec<Option<(f64, [f64; 3])>> = vec![None; n_loads];
        let mut frames = Vec::with_capacity(shown.len());
        let mut points = Vec::with_capacity(shown.len());
        let mut drawn = BBox::default();
        let plotted: Vec<usize> = sc.plot.clone();
        for (row, &k) in shown.iter().enumerate() {
            let mut q = traj.states[k].clone();
            for &c in &modal {
                q[c] *= beams;
            }
            for &c in &strokes {
                q[c] *= absorbers;
            }
            kin.at(&mut g, &q);
            kin.extend(&mut drawn);
            let mut f: Vec<f64> = Vec::new();
            for b in 0..nb {
                f.extend(kin.origins[b].map(round));
                f.extend(quaternion(&kin.rotations[b]).map(round4));
            }
            for bi in 0..spec.beams.len() {
                for s in 0..BEAM_SAMPLES {
                    f.extend(kin.points[n_user_points + bi * BEAM_SAMPLES + s].map(round));
                }
            }
            for (r, p) in &kin.sliders {
                f.extend(r.map(round));
                f.extend(p.map(round));
            }
            for p in &kin.points[..n_user_points] {
                f.extend(p.map(round));
            }
            if n_loads > 0 {
                let at = g.load_arrows(traj.t[k], &q, rates(k), &traj.inputs[k]);
                for (l, (p, _)) in at.iter().enumerate() {
                    let force = forces[row][l];
                    let on = f_max > 0.0 && norm(force) > 1e-9 * f_max;
                    if on {
                        last_on[l] = Some((traj.t[k], force));
                    }
                    let shown_force = match last_on[l] {
                        _ if on => force,
                        Some((t0, f0)) if traj.t[k] - t0 <= hold => f0,
                        _ => [0.0; 3],
                    };
                    f.extend(p.map(round));
                    f.extend(shown_force.map(|x| round4(x / f_max.max(1e-300))));
                }
            }
            for &o in &plotted {
                f.push(traj.rows[k][o]);
            }
            points.push(kin.points[..n_user_points].to_vec());
            frames.push(f);
        }
        // Whether everything moves in a plane: the positions only, before the shapes.
        let positions = drawn;
        // The bodies' extents in their frames: their attachments at q = 0.
        let mut spans = vec![0.0f64; nb];
        {
            let zeros = vec![0.0; traj.states[0].len()];
            kin.at(&mut g, &zeros);
            for j in &spec.joints {
                if j.parent > 0 && j.child > 0 {
                    let p = kin.local(j.parent - 1, kin.origins[j.child - 1]);
                    spans[j.parent - 1] = spans[j.parent - 1].max(norm(p));
                }
            }
            for (i, p) in spec.points[..n_user_points].iter().enumerate() {
                if p.body > 0 {
                    let l = kin.local(p.body - 1, kin.points[i]);
                    spans[p.body - 1] = spans[p.body - 1].max(norm(l));
                }
            }
            for (i, b) in spec.bodies.iter().enumerate().skip(1) {
                spans[i - 1] = spans[i - 1].max(norm(b.com.map(ev)));
            }
        }
        let bodies = body_shapes(&spec, &ev, radius, &spans);
        // The shapes in the scene's extent.
        for &k in &shown {
            kin.at(&mut g, &traj.states[k]);
            for (i, b) in bodies.iter().enumerate() {
                let half = 0.5
                    * match b.shape {
                        "box" => norm([b.size[0], b.size[1], b.size[2]]),
                        "sphere" => 2.0 * b.size[0],
                        "cylinder" => (4.0 * b.size[0] * b.size[0] + b.size[1] * b.size[1]).sqrt(),
                        _ => 0.0,
                    };
                let r = &kin.rotations[i];
                let c: [f64; 3] = std::array::from_fn(|a| {
                    kin.origins[i][a] + (0..3).map(|j| r[a][j] * b.at[j]).sum::<f64>()
                });
                for a in 0..3 {
                    let mut lo = c;
                    lo[a] -= half;
                    let mut hi = c;
                    hi[a] += half;
                    drawn.add(lo);
                    drawn.add(hi);
                }
            }
        }
        let radius = radius.max(drawn.radius());
        let centre = drawn.centre();
        let up = up_direction(&spec, &ev);
        let camera = camera_for(&positions, centre, radius, up);
        let t: Vec<f64> = shown.iter().map(|&k| traj.t[k]).collect();
        let arrows = impulse_arrows(sc, traj, &shown, &mut g, &kin);

        let title = format!("{} ({})", sc.name, sc.model.name());
        let hex = |c: [u8; 3]| format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
        let beam_radius: Vec<f64> = (spec.beams.iter().enumerate())
            .map(|(bi, b)| {
                let vis = spec.bodies[b.body].visual.as_ref();
                vis.and_then(|v| v.size.first().map(|&e| ev(e)))
                    .unwrap_or_else(|| (0.012 * beam_len[bi]).max(0.004 * radius))
            })
            .collect();
        let doc = json!({
            "title": title,
            "scenario": sc.name,
            "model": sc.model.name(),
            "duration": sc.duration,
            "radius": radius,
            "centre": centre,
            "up": up,
            "floor": floor(&drawn, up),
            "camera": {"position": camera.0, "target": camera.1, "up": camera.2, "fov": camera.3},
            "exaggeration": {"beams": beams, "absorbers": absorbers},
            "bodies": bodies.iter().map(|b| json!({
                "name": b.name, "shape": b.shape, "size": b.size, "at": b.at,
                "rotation": b.rotation, "colour": hex(b.colour),
            })).collect::<Vec<_>>(),
            "joints": spec.joints.iter().filter(|j| j.child > 0).map(|j| json!({
                "name": j.name, "body": j.child - 1,
            })).collect::<Vec<_>>(),
            "beams": spec.beams.iter().enumerate().map(|(bi, b)| {
                let vis = spec.bodies[b.body].visual.as_ref();
                let hidden = vis.is_some_and(|v| v.shape == Some(VisualShape::None));
                json!({
                    "name": b.name,
                    "samples": BEAM_SAMPLES,
                    "radius": beam_radius[bi],
                    "colour": hex(vis.and_then(|v| v.colour).unwrap_or(BEAM_COLOUR)),
                    "hidden": hidden,
                })
            }).collect::<Vec<_>>(),
            "absorbers": spec.absorbers.iter().enumerate().map(|(i, a)| json!({
                "name": absorber_name(&spec, i),
                "coordinate": spec.coords[a.coord].name,
                "size": (0.035 * radius).max(1e-6),
            })).collect::<Vec<_>>(),
            "points": spec.points[..n_user_points].iter().enumerate().map(|(i, p)| json!({
                "name": p.name, "colour": hex(POINT_COLOURS[i % POINT_COLOURS.len()]),
            })).collect::<Vec<_>>(),
            "arrows": arrows,
            "loads": {"count": n_loads, "largest": f_max},
            "outputs": plotted.iter().map(|&o| json!({
                "name": traj.names[o],
                "unit": traj.units.get(o).cloned().unwrap_or_default(),
            })).collect::<Vec<_>>(),
            "t": t,
            "frames": frames,
        });
        Ok(Scene {
            title,
            radius,
            exaggeration: (beams, absorbers),
            t,
            points,
            camera,
            doc,
        })
    }

    /// The scene as the page reads it.
    pub fn to_json(&self) -> &Value {
        &self.doc
    }
}

/// The name of absorber `i` (its coordinate's, the model keeps no other).
fn absorber_name(spec: &ModelSpec, i: usize) -> String {
    spec.coords[spec.absorbers[i].coord].name.clone()
}

/// Adds [`BEAM_SAMPLES`] material points along each beam after the model's own points.
fn add_beam_samples(spec: &mut ModelSpec) {
    for bi in 0..spec.beams.len() {
        let (body, length) = (spec.beams[bi].body, spec.beams[bi].length);
        for s in 0..BEAM_SAMPLES {
            let frac = spec.arena.float(s as f64 / (BEAM_SAMPLES - 1) as f64);
            let x = spec.arena.mul(length, frac);
            let zero = spec.arena.zero();
            spec.points.push(Point {
                name: format!("view.{bi}.{s}"),
                body,
                at: [x, zero, zero],
                location: Location::Material { beam: bi, x },
            });
        }
    }
}

/// The values of every symbol with the parameters `params` (the others zero, the derived
/// constants filled in).
fn symbol_values(spec: &ModelSpec, params: &[f64]) -> Vec<f64> {
    let mut v = spec.default_symbol_values();
    for (p, &x) in spec.params.iter().zip(params) {
        v[p.sym.index()] = x;
    }
    spec.fill_derived(&mut v);
    v
}

/// The factor that makes a largest deflection `ratio` (of its reference length) about
/// `target`: 1, 2 or 5 times a power of ten, never below 1.
fn visible_factor(ratio: f64, target: f64) -> f64 {
    if ratio.is_nan() || ratio <= 0.0 || ratio >= target / 1.5 {
        return 1.0;
    }
    let f = (target / ratio).min(1e6);
    let p = 10f64.powi(f.log10().floor() as i32);
    let m = f / p;
    let nice = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    (nice * p).max(1.0)
}

/// The evaluated kinematics of one state.
struct Kinematics {
    rotations: Vec<[[f64; 3]; 3]>,
    origins: Vec<[f64; 3]>,
    points: Vec<[f64; 3]>,
    sliders: Vec<([f64; 3], [f64; 3])>,
}

impl Kinematics {
    fn new(g: &GenericModel, nb: usize, np: usize) -> Kinematics {
        debug_assert_eq!(g.n_points(), np);
        Kinematics {
            rotations: vec![[[0.0; 3]; 3]; nb],
            origins: vec![[0.0; 3]; nb],
            points: vec![[0.0; 3]; np],
            sliders: Vec::new(),
        }
    }

    /// Evaluates everything at the coordinates `q`.
    fn at(&mut self, g: &mut GenericModel, q: &[f64]) {
        g.body_rotations(q, &mut self.rotations);
        g.body_origins(q, &mut self.origins);
        g.point_positions(q, &mut self.points);
        self.sliders = g.slider_positions(q);
    }

    /// Grows `b` by every drawn position.
    fn extend(&self, b: &mut BBox) {
        self.origins.iter().for_each(|p| b.add(*p));
        self.points.iter().for_each(|p| b.add(*p));
        for (r, p) in &self.sliders {
            b.add(*r);
            b.add(*p);
        }
    }

    /// `p` (ground) in the frame of body `body`.
    fn local(&self, body: usize, p: [f64; 3]) -> [f64; 3] {
        let (r, o) = (&self.rotations[body], self.origins[body]);
        let d = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
        std::array::from_fn(|j| (0..3).map(|i| r[i][j] * d[i]).sum())
    }
}

/// The lowest of the box's corners along `up` (where the view puts its grid).
fn floor(b: &BBox, up: [f64; 3]) -> f64 {
    if b.empty() {
        return 0.0;
    }
    (0..8)
        .map(|c| {
            let p: [f64; 3] =
                std::array::from_fn(|i| if c >> i & 1 == 0 { b.lo[i] } else { b.hi[i] });
            p[0] * up[0] + p[1] * up[1] + p[2] * up[2]
        })
        .fold(f64::INFINITY, f64::min)
}

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug)]
struct BBox {
    lo: [f64; 3],
    hi: [f64; 3],
}

impl Default for BBox {
    fn default() -> Self {
        BBox {
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
        }
    }
}

impl BBox {
    fn add(&mut self, p: [f64; 3]) {
        if p.iter().all(|x| x.is_finite()) {
            for (i, &x) in p.iter().enumerate() {
                self.lo[i] = self.lo[i].min(x);
                self.hi[i] = self.hi[i].max(x);
            }
        }
    }

    fn empty(&self) -> bool {
        self.lo[0] > self.hi[0]
    }

    fn centre(&self) -> [f64; 3] {
        if self.empty() {
            return [0.0; 3];
        }
        std::array::from_fn(|i| 0.5 * (self.lo[i] + self.hi[i]))
    }

    fn radius(&self) -> f64 {
        if self.empty() {
            return 0.0;
        }
        0.5 * norm(std::array::from_fn(|i| self.hi[i] - self.lo[i]))
    }

    fn extent(&self, i: usize) -> f64 {
        if self.empty() {
            0.0
        } else {
            self.hi[i] - self.lo[i]
        }
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// The quaternion (x, y, z, w) of a rotation matrix.
fn quaternion(r: &[[f64; 3]; 3]) -> [f64; 4] {
    let m = Matrix3::from_fn(|i, j| r[i][j]);
    let rot = nalgebra::Rotation3::from_matrix_unchecked(m);
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
    [q.i, q.j, q.k, q.w]
}

/// The drawn shape of every rigid body (beams are drawn apart: `none` here); `spans`
/// are the bodies' extents (the farthest of their attachments from their frames' origins).
fn body_shapes(
    spec: &ModelSpec,
    ev: &dyn Fn(kanegen_frontend::symbolic::Expr) -> f64,
    radius: f64,
    spans: &[f64],
) -> Vec<BodyShape> {
    let mut out = Vec::new();
    for (i, b) in spec.bodies.iter().enumerate().skip(1) {
        let colour = (b.visual.as_ref().and_then(|v| v.colour))
            .unwrap_or(BODY_COLOURS[(i - 1) % BODY_COLOURS.len()]);
        let com = b.com.map(ev);
        let at = (b.visual.as_ref().and_then(|v| v.at)).map_or(com, |a| a.map(ev));
        let mut shape = BodyShape {
            name: b.name.clone(),
            shape: "none",
            size: Vec::new(),
            at,
            rotation: [0.0, 0.0, 0.0, 1.0],
            colour,
        };
        let is_beam = spec.beams.iter().any(|bm| bm.body == i);
        let vis = b.visual.as_ref();
        match vis.and_then(|v| v.shape) {
            _ if is_beam => {}
            Some(VisualShape::None) => {}
            Some(VisualShape::Box) => {
                shape.shape = "box";
                shape.size = vis.map_or(Vec::new(), |v| v.size.iter().map(|&e| ev(e)).collect());
            }
            Some(VisualShape::Sphere) => {
                shape.shape = "sphere";
                shape.size = vis.map_or(Vec::new(), |v| v.size.iter().map(|&e| ev(e)).collect());
            }
            Some(VisualShape::Cylinder) => {
                shape.shape = "cylinder";
                shape.size = vis.map_or(Vec::new(), |v| v.size.iter().map(|&e| ev(e)).collect());
                // three.js cylinders lie along y: turn y onto the body axis.
                shape.rotation = match vis.and_then(|v| v.axis).unwrap_or(0) {
                    0 => [
                        0.0,
                        0.0,
                        -std::f64::consts::FRAC_1_SQRT_2,
                        std::f64::consts::FRAC_1_SQRT_2,
                    ],
                    2 => [
                        std::f64::consts::FRAC_1_SQRT_2,
                        0.0,
                        0.0,
                        std::f64::consts::FRAC_1_SQRT_2,
                    ],
                    _ => [0.0, 0.0, 0.0, 1.0],
                };
            }
            None => {
                let (kind, size, rotation) = inertia_shape(b, ev, radius, spans[i - 1]);
                shape.shape = kind;
                shape.size = size;
                shape.rotation = rotation;
                if vis.and_then(|v| v.at).is_none() {
                    shape.at = com;
                }
            }
        }
        out.push(shape);
    }
    out
}

/// The uniform solid with the principal moments of `b` about its centre of mass: a
/// circular cylinder when two moments are equal and the third fits one (a disk, a rod:
/// radius and length, its axis three.js's `y`), else a box (edges); turned along the
/// principal axes. Sizes at least a fortieth of the scene and a twentieth of the largest,
/// shrunk (same proportions) to the body's extent `span` when it is larger; a ball (its
/// radius) for a point mass.
fn inertia_shape(
    b: &kanegen_frontend::model::Body,
    ev: &dyn Fn(kanegen_frontend::symbolic::Expr) -> f64,
    radius: f64,
    span: f64,
) -> (&'static str, Vec<f64>, [f64; 4]) {
    let m = ev(b.mass);
    let inertia = Matrix3::from_fn(|i, j| ev(b.inertia[i][j]));
    let scale = inertia.abs().max();
    let tiny = scale.is_nan() || scale <= 1e-12 * m * radius * radius;
    if m.is_nan() || m <= 0.0 || tiny {
        return ("sphere", vec![0.03 * radius], [0.0, 0.0, 0.0, 1.0]);
    }
    let eig = SymmetricEigen::new(inertia);
    let l = eig.eigenvalues;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * scale;
    // The axis of symmetry: the moment unlike the other two (equal ones).
    let axis = (0..3).find(|&k| {
        let (a, c) = ((k + 1) % 3, (k + 2) % 3);
        close(l[a], l[c]) && !close(l[k], l[a])
    });
    let cylinder = axis.and_then(|k| {
        let p = l[(k + 1) % 3];
        let r2 = 2.0 * l[k] / m;
        let h2 = 12.0 * p / m - 3.0 * r2;
        (h2 >= -1e-9 * (r2 + 12.0 * p / m)).then(|| (k, r2.sqrt(), h2.max(0.0).sqrt()))
    });
    let e = eig.eigenvectors;
    let (shape, mut size, axes) = match cylinder {
        Some((k, r, h)) => {
            // Columns: three.js's x, y (the cylinder's axis), z in body coordinates.
            let (x, y) = (e.column((k + 1) % 3).into_owned(), e.column(k).into_owned());
            let axes = Matrix3::from_columns(&[x, y, x.cross(&y)]);
            ("cylinder", vec![r, h], axes)
        }
        None => {
            let edges = (0..3)
                .map(|k| {
                    let (a, c) = ((k + 1) % 3, (k + 2) % 3);
                    (6.0 * (l[a] + l[c] - l[k]) / m).max(0.0).sqrt()
                })
                .collect();
            let mut axes = e;
            if axes.determinant() < 0.0 {
                axes.column_mut(2).neg_mut();
            }
            ("box", edges, axes)
        }
    };
    // The extents along the shape's axes (a cylinder's are its diameter and length).
    let extent = |size: &[f64]| -> f64 {
        match shape {
            "cylinder" => (2.0 * size[0]).max(size[1]),
            _ => size.iter().copied().fold(0.0, f64::max),
        }
    };
    let mut largest = extent(&size);
    if span > 0.0 && largest > span {
        size.iter_mut().for_each(|x| *x *= span / largest);
        largest = span;
    }
    let least = (0.05 * largest).max(0.025 * radius);
    match shape {
        "cylinder" => {
            size[0] = size[0].max(0.5 * least);
            size[1] = size[1].max(least);
        }
        _ => size.iter_mut().for_each(|x| *x = x.max(least)),
    }
    let rot = nalgebra::Rotation3::from_matrix_unchecked(axes);
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
    (shape, size, [q.i, q.j, q.k, q.w])
}

/// Up in the picture: against gravity, else the ground's `y`.
fn up_direction(
    spec: &ModelSpec,
    ev: &dyn Fn(kanegen_frontend::symbolic::Expr) -> f64,
) -> [f64; 3] {
    if let Some(g) = &spec.gravity {
        let g = g.map(ev);
        let n = norm(g);
        if n > 0.0 {
            return [-g[0] / n, -g[1] / n, -g[2] / n];
        }
    }
    [0.0, 1.0, 0.0]
}

/// The camera: looking at the centre, from far enough that the scene's sphere fits
/// (vertical field of view 40°); a scene whose positions `b` lie in a plane is seen
/// square on, any other from above and aside.
fn camera_for(
    b: &BBox,
    centre: [f64; 3],
    radius: f64,
    up: [f64; 3],
) -> ([f64; 3], [f64; 3], [f64; 3], f64) {
    let fov: f64 = 40.0;
    let dist = radius / (fov.to_radians() / 2.0).sin() * 1.05;
    let flat = (0..3).find(|&i| b.extent(i) <= 1e-6 * radius.max(1e-300));
    let (dir, up) = match flat {
        Some(i) => {
            let mut d = [0.0; 3];
            d[i] = 1.0;
            // Up must not be along the line of sight: take the plane's next axis then.
            let up = if up[i].abs() > 0.9 {
                let mut u = [0.0; 3];
                u[(i + 1) % 3] = 1.0;
                u
            } else {
                up
            };
            (d, up)
        }
        None => {
            // From above and aside: a direction with a component along up.
            let side = if up[2].abs() > 0.9 {
                [1.0, -1.3, 0.0]
            } else {
                [1.0, 0.0, -1.3]
            };
            let d: [f64; 3] = std::array::from_fn(|i| side[i] + 0.8 * up[i]);
            let n = norm(d);
            (d.map(|x| x / n), up)
        }
    };
    let pos = std::array::from_fn(|i| centre[i] + dist * dir[i]);
    (pos, centre, up, fov)
}

/// The impulses as arrows: where (a named point), the direction in the ground frame when
/// it acts, and while it is shown (from its time, for a fiftieth of the run or three
/// shown samples, whichever is longer).
fn impulse_arrows(
    sc: &Scenario,
    traj: &Trajectory,
    shown: &[usize],
    g: &mut GenericModel,
    kin: &Kinematics,
) -> Vec<Value> {
    let nb = kin.rotations.len();
    let mut rot = vec![[[0.0; 3]; 3]; nb];
    let dt = if shown.len() > 1 {
        traj.t[shown[1]] - traj.t[shown[0]]
    } else {
        0.0
    };
    let mut out = Vec::new();
    for e in &sc.events {
        let Event::Impulse {
            t,
            point,
            frame,
            direction,
            magnitude,
        } = e
        else {
            continue;
        };
        let k = traj.t.partition_point(|&s| s < *t).min(traj.t.len() - 1);
        let d = match frame {
            None => *direction,
            Some(b) => {
                g.body_rotations(&traj.states[k], &mut rot);
                std::array::from_fn(|i| (0..3).map(|j| rot[*b][i][j] * direction[j]).sum())
            }
        };
        let (d, s) = if *magnitude < 0.0 {
            (d.map(|x| -x), -magnitude)
        } else {
            (d, *magnitude)
        };
        out.push(json!({
            "kind": "impulse",
            "point": point,
            "direction": d,
            "from": t,
            "to": t + (sc.duration / 50.0).max(3.0 * dt),
            "label": format!("impulse {} N s", crate::sim::report::number(s)),
        }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body of mass `m` at its frame's origin with the principal moments `moments`
    /// along its axes.
    fn body_with(
        a: &mut kanegen_frontend::symbolic::ExprArena,
        m: f64,
        moments: [f64; 3],
    ) -> kanegen_frontend::model::Body {
        let zero = a.zero();
        let mut inertia = [[zero; 3]; 3];
        for (i, row) in inertia.iter_mut().enumerate() {
            row[i] = a.float(moments[i]);
        }
        kanegen_frontend::model::Body {
            name: "b".into(),
            mass: a.float(m),
            com: [zero; 3],
            inertia,
            frame: 0,
            visual: None,
        }
    }

    #[test]
    fn the_factor_makes_small_deflections_visible_and_leaves_large_ones() {
        // 1/7 of the length is wanted: 0.1 % needs about 143, rounded down to 100.
        assert_eq!(visible_factor(1e-3, 1.0 / 7.0), 100.0);
        assert_eq!(visible_factor(0.02, 1.0 / 7.0), 5.0);
        assert_eq!(visible_factor(0.05, 1.0 / 7.0), 2.0);
        assert_eq!(visible_factor(0.2, 1.0 / 7.0), 1.0);
        assert_eq!(visible_factor(0.0, 1.0 / 7.0), 1.0);
        assert_eq!(visible_factor(f64::NAN, 1.0 / 7.0), 1.0);
    }

    #[test]
    fn quaternions_turn_as_their_matrices() {
        // A quarter turn about z: x → y.
        let r = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        let q = quaternion(&r);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for (a, b) in q.iter().zip([0.0, 0.0, h, h]) {
            assert!((a - b).abs() < 1e-15, "{q:?}");
        }
    }

    /// The box of a uniform box's inertia is that box, turned as its principal axes.
    #[test]
    fn the_inertia_box_of_a_box_is_the_box() {
        let mut a = kanegen_frontend::symbolic::ExprArena::new();
        let (m, e) = (3.0, [0.4, 0.2, 0.1]);
        let moment = |i: usize| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            m * (e[j] * e[j] + e[k] * e[k]) / 12.0
        };
        let body = body_with(&mut a, m, [moment(0), moment(1), moment(2)]);
        let zero = a.zero();
        let ev = |x| a.eval(x, &[]);
        let (kind, edges, rot) = inertia_shape(&body, &ev, 1.0, 0.0);
        assert_eq!(kind, "box");
        // Along the principal axes in some order: the same three edges.
        let mut got = edges.clone();
        got.sort_by(f64::total_cmp);
        for (g, w) in got.iter().zip([0.1, 0.2, 0.4]) {
            assert!((g - w).abs() < 1e-12, "{edges:?}");
        }
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            rot[3], rot[0], rot[1], rot[2],
        ));
        // Each turned edge lies along the body axis of the same length.
        for (k, &len) in edges.iter().enumerate() {
            let mut v = nalgebra::Vector3::zeros();
            v[k] = 1.0;
            let w = q * v;
            let axis = e.iter().position(|&x| (x - len).abs() < 1e-12).unwrap();
            assert!((w[axis].abs() - 1.0).abs() < 1e-12, "{w:?}");
        }
        // A longer box than its attachments shrinks to their extent; a point mass is a
        // ball.
        let (_, short, _) = inertia_shape(&body, &ev, 1.0, 0.2);
        assert!((short.iter().copied().fold(0.0, f64::max) - 0.2).abs() < 1e-12);
        let point = kanegen_frontend::model::Body {
            inertia: [[zero; 3]; 3],
            ..body
        };
        assert_eq!(inertia_shape(&point, &ev, 1.0, 0.0).0, "sphere");
    }

    /// The solid of a uniform cylinder's inertia (radius 0.3, length 0.5, along z) is that
    /// cylinder, its axis (three.js's y) turned onto z; a rod's is a thin cylinder.
    #[test]
    fn the_inertia_shape_of_a_cylinder_is_the_cylinder() {
        let mut a = kanegen_frontend::symbolic::ExprArena::new();
        let (m, r, h) = (2.0, 0.3, 0.5);
        let perp = m * (3.0 * r * r + h * h) / 12.0;
        let body = body_with(&mut a, m, [perp, perp, m * r * r / 2.0]);
        let ev = |x| a.eval(x, &[]);
        let (kind, size, rot) = inertia_shape(&body, &ev, 1.0, 0.0);
        assert_eq!(kind, "cylinder");
        assert!(
            (size[0] - r).abs() < 1e-12 && (size[1] - h).abs() < 1e-12,
            "{size:?}"
        );
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            rot[3], rot[0], rot[1], rot[2],
        ));
        let y = q * nalgebra::Vector3::y();
        assert!((y.z.abs() - 1.0).abs() < 1e-12, "{y:?}");
        // A rod along x (no moment about it): a cylinder along x, as thin as allowed.
        let rod = body_with(&mut a, m, [0.0, perp, perp]);
        let ev = |x| a.eval(x, &[]);
        let (kind, size, rot) = inertia_shape(&rod, &ev, 1.0, 0.0);
        assert_eq!(kind, "cylinder");
        assert!((size[1] - (12.0 * perp / m).sqrt()).abs() < 1e-12 && size[0] < 0.1 * size[1]);
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            rot[3], rot[0], rot[1], rot[2],
        ));
        assert!(((q * nalgebra::Vector3::y()).x.abs() - 1.0).abs() < 1e-12);
    }
}

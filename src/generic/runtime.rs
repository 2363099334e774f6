//! The generic solver behind the runtime traits of `kanegen_models`: [`Generic`] is a
//! model file read at run time as a [`Model`], [`GenericBound`] its bound form as a
//! [`BoundModel`]. Through them the simulator, `eval` and the analysis take a model the
//! same way whichever solver serves it.
//!
//! Every method of [`BoundModel`] is served: the mass matrix, forcing and accelerations,
//! the energies, the named points and the bodies by the recursions of [`GenericModel`].
//! Two are numerical where the generated code's are symbolic: the Jacobians of
//! [`BoundModel::linearization`] and the input matrix are central differences of the
//! solver's own mass matrix and forcing ([`GenericModel::linearization`],
//! [`GenericModel::input_matrix`]).

use std::collections::HashSet;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, PoisonError};

use kanegen_models::{BoundModel, Model};

use super::GenericModel;
use super::reduce::{self, Expanded};

/// The solver's name, as [`Model::solver`] reports it.
pub const SOLVER: &str = "generic";

/// What a [`Generic`] model shares with its bound models.
struct Inner {
    model: kanegen_frontend::model::ModelSpec,
    text: String,
    origin: String,
    defaults: Vec<f64>,
    coordinates: Vec<&'static str>,
    /// The independent speeds (all of them without constraints).
    speeds: Vec<&'static str>,
    dependent: Vec<&'static str>,
    parameters: Vec<&'static str>,
    inputs: Vec<&'static str>,
    points: Vec<&'static str>,
    bodies: Vec<&'static str>,
}

/// A model file served by the generic solver, as a [`Model`]. Cloning it is cheap (the
/// bound models hold a clone).
///
/// The traits hand out names as slices of `&str`; this model keeps them interned for the
/// life of the program (each distinct name is stored once, however many models use it).
#[derive(Clone)]
pub struct Generic(Arc<Inner>);

/// `s` stored once for the life of the program.
fn intern(s: &str) -> &'static str {
    static NAMES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut names = NAMES
        .get_or_init(Mutex::default)
        .lock()
        .unwrap_or_else(PoisonError::into_inner);
    if let Some(&x) = names.get(s) {
        return x;
    }
    let x: &'static str = Box::leak(s.to_owned().into_boxed_str());
    names.insert(x);
    x
}

impl Generic {
    /// Reads a model file (`origin` names it in messages) for the generic solver.
    pub fn load(text: &str, origin: &str) -> Result<Generic, String> {
        let model = kanegen_frontend::model::load(text, origin).map_err(|e| e.to_string())?;
        Generic::new(model, text, origin)
    }

    /// A validated model (read from `text`, named `origin`) for the generic solver. It is
    /// bound once at its defaults here, so that binding it later cannot fail: what the
    /// solver can refuse does not depend on parameter values.
    pub fn new(
        model: kanegen_frontend::model::ModelSpec,
        text: &str,
        origin: &str,
    ) -> Result<Generic, String> {
        let defaults: Vec<f64> = model.params.iter().map(|p| p.default).collect();
        GenericModel::new(&model, &defaults)?;
        let names = |v: &mut dyn Iterator<Item = &str>| v.map(intern).collect::<Vec<_>>();
        Ok(Generic(Arc::new(Inner {
            coordinates: names(&mut model.coords.iter().map(|c| c.name.as_str())),
            speeds: names(
                &mut (model.independent().into_iter()).map(|k| model.speeds[k].name.as_str()),
            ),
            dependent: names(
                &mut (model.constraints.iter()).map(|c| model.speeds[c.dependent].name.as_str()),
            ),
            parameters: names(&mut model.params.iter().map(|p| p.name.as_str())),
            inputs: names(&mut model.inputs.iter().map(|i| i.0.as_str())),
            points: names(&mut model.points.iter().map(|p| p.name.as_str())),
            bodies: names(&mut model.bodies.iter().skip(1).map(|b| b.name.as_str())),
            defaults,
            text: text.to_owned(),
            origin: origin.to_owned(),
            model,
        })))
    }

    /// The validated model.
    pub fn model(&self) -> &kanegen_frontend::model::ModelSpec {
        &self.0.model
    }

    /// Binds parameter values (in [`Model::parameters`] order) as a [`GenericModel`], for
    /// exclusive, allocation-free evaluations. Panics on a wrong length.
    pub fn bind_generic(&self, params: &[f64]) -> GenericModel {
        let n = self.0.defaults.len();
        assert_eq!(
            params.len(),
            n,
            "model `{}` has {n} parameters, {} values were given",
            self.0.model.name,
            params.len()
        );
        GenericModel::new(&self.0.model, params)
            .expect("the model was bound at its defaults when it was read")
    }
}

impl Model for Generic {
    fn name(&self) -> &str {
        &self.0.model.name
    }
    fn origin(&self) -> &str {
        &self.0.origin
    }
    fn description(&self) -> &str {
        // As the generated code has it.
        self.0.model.description.trim()
    }
    fn source(&self) -> &str {
        &self.0.text
    }
    fn coordinates(&self) -> &[&str] {
        &self.0.coordinates
    }
    fn speeds(&self) -> &[&str] {
        &self.0.speeds
    }
    fn dependent_speeds(&self) -> &[&str] {
        &self.0.dependent
    }
    fn parameters(&self) -> &[&str] {
        &self.0.parameters
    }
    fn default_parameters(&self) -> Vec<f64> {
        self.0.defaults.clone()
    }
    fn inputs(&self) -> &[&str] {
        &self.0.inputs
    }
    fn points(&self) -> &[&str] {
        &self.0.points
    }
    fn bodies(&self) -> &[&str] {
        &self.0.bodies
    }
    fn bind(&self, params: &[f64]) -> Box<dyn BoundModel> {
        Box::new(GenericBound {
            state: Mutex::new(self.bind_generic(params)),
            model: self.clone(),
        })
    }
    fn solver(&self) -> &str {
        SOLVER
    }
    fn coordinate_units(&self) -> Vec<String> {
        self.0.model.coordinate_units.clone()
    }
    fn input_units(&self) -> Vec<String> {
        self.0.model.input_units.clone()
    }
}

/// A [`Generic`] model with bound parameters, as a [`BoundModel`]. Its evaluations share
/// one set of buffers behind a lock, so a bound model used by several threads at once
/// serves them in turn (each run of a sweep binds its own).
pub struct GenericBound {
    model: Generic,
    state: Mutex<GenericModel>,
}

impl GenericBound {
    fn lock(&self) -> MutexGuard<'_, GenericModel> {
        // A panic (a wrong slice length) leaves the buffers usable.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Whether the model has nonholonomic constraints (then every evaluation eliminates
    /// the dependent speeds, [`super::reduce`]).
    fn constrained(&self) -> bool {
        !self.model.0.dependent.is_empty()
    }

    /// The constraints solved at the state (all speeds, `C`, `a_D`).
    fn expand(&self, g: &mut GenericModel, t: f64, q: &[f64], qd: &[f64]) -> Expanded {
        assert_eq!(
            qd.len(),
            self.model.0.speeds.len(),
            "expected {} speeds, got {}",
            self.model.0.speeds.len(),
            qd.len()
        );
        reduce::expand(g, t, q, qd)
    }

    /// `f(model, constraints solved)` at the state: the evaluation of all speeds that a
    /// constrained model's method reduces.
    fn with_full<R>(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        f: impl FnOnce(&mut GenericModel, &Expanded) -> R,
    ) -> R {
        let mut g = self.lock();
        let e = self.expand(&mut g, t, q, qd);
        f(&mut g, &e)
    }

    /// The reduced mass matrix and forcing.
    fn reduced(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        u: &[f64],
        m_out: &mut [f64],
        f_out: &mut [f64],
    ) {
        self.with_full(t, q, qd, |g, e| {
            let n = e.full.len();
            let (mut m, mut f) = (vec![0.0; n * n], vec![0.0; n]);
            g.mass_matrix_and_forcing(t, q, &e.full, u, &mut m, &mut f);
            e.reduce(&m, &f, m_out, f_out);
        });
    }
}

impl BoundModel for GenericBound {
    fn model(&self) -> &dyn Model {
        &self.model
    }
    fn mass_matrix(&self, q: &[f64], out: &mut [f64]) {
        if self.constrained() {
            let ni = self.model.0.speeds.len();
            let mut f = vec![0.0; ni];
            let zero_u = vec![0.0; self.model.0.inputs.len()];
            return self.reduced(0.0, q, &vec![0.0; ni], &zero_u, out, &mut f);
        }
        self.lock().mass_matrix(q, out);
    }
    fn dynamics(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        u: &[f64],
        m_out: &mut [f64],
        f_out: &mut [f64],
    ) {
        if self.constrained() {
            return self.reduced(t, q, qd, u, m_out, f_out);
        }
        self.lock()
            .mass_matrix_and_forcing(t, q, qd, u, m_out, f_out);
    }
    fn forcing(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        if self.constrained() {
            let ni = qd.len();
            let mut m = vec![0.0; ni * ni];
            return self.reduced(t, q, qd, u, &mut m, out);
        }
        self.lock().forcing(t, q, qd, u, out);
    }
    fn coordinate_forces(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        if self.constrained() {
            return self.with_full(t, q, qd, |g, e| {
                let mut full = vec![0.0; e.full.len()];
                g.coordinate_forces(t, q, &e.full, u, &mut full);
                out.copy_from_slice(&e.project(&full));
            });
        }
        self.lock().coordinate_forces(t, q, qd, u, out);
    }
    fn qdd(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        if self.constrained() {
            let ni = qd.len();
            let (mut m, mut f) = (vec![0.0; ni * ni], vec![0.0; ni]);
            self.reduced(t, q, qd, u, &mut m, &mut f);
            let mut ldl = super::ldl::Ldl::new(ni);
            ldl.solve(&m, &f, out);
            return;
        }
        self.lock().qdd(t, q, qd, u, out);
    }
    fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        if self.constrained() {
            return self.with_full(0.0, q, qd, |g, e| g.kinetic_energy(q, &e.full));
        }
        self.lock().kinetic_energy(q, qd)
    }
    fn potential_energy(&self, q: &[f64]) -> f64 {
        self.lock().potential_energy(q)
    }
    fn point_positions(&self, q: &[f64], out: &mut [[f64; 3]]) {
        self.lock().point_positions(q, out);
    }
    fn point_velocities(&self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]) {
        if self.constrained() {
            return self.with_full(0.0, q, qd, |g, e| g.point_velocities(q, &e.full, out));
        }
        self.lock().point_velocities(q, qd, out);
    }
    fn body_angular_velocities(&self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]) {
        if self.constrained() {
            return self.with_full(0.0, q, qd, |g, e| {
                g.body_angular_velocities(q, &e.full, out);
            });
        }
        self.lock().body_angular_velocities(q, qd, out);
    }
    fn body_rotations(&self, q: &[f64], out: &mut [[[f64; 3]; 3]]) {
        self.lock().body_rotations(q, out);
    }
    fn point_accelerations(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [[f64; 3]]) {
        if self.constrained() {
            return self.with_full(0.0, q, qd, |g, e| {
                g.point_accelerations(q, &e.full, &e.full_rates(qdd), out);
            });
        }
        self.lock().point_accelerations(q, qd, qdd, out);
    }
    fn input_matrix(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        if self.constrained() {
            return self.with_full(t, q, qd, |g, e| {
                let (n, ni) = (e.full.len(), u.len());
                let mut full = vec![0.0; n * ni];
                g.input_matrix(t, q, &e.full, u, &mut full);
                for k in 0..ni {
                    let col: Vec<f64> = (0..n).map(|r| full[r * ni + k]).collect();
                    for (i, x) in e.project(&col).into_iter().enumerate() {
                        out[i * ni + k] = x;
                    }
                }
            });
        }
        self.lock().input_matrix(t, q, qd, u, out);
    }
    fn linearization(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        u: &[f64],
        k_out: &mut [f64],
        c_out: &mut [f64],
    ) {
        if self.constrained() {
            // Central differences of the reduced residual, as for the full one.
            let n = qd.len();
            return super::central_jacobians(q, qd, qdd, k_out, c_out, |q, qd| {
                let (mut m, mut f) = (vec![0.0; n * n], vec![0.0; n]);
                self.reduced(t, q, qd, u, &mut m, &mut f);
                (m, f)
            });
        }
        self.lock().linearization(t, q, qd, qdd, u, k_out, c_out);
    }
    fn kinematics(&self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        if self.constrained() {
            return self.with_full(0.0, q, qd, |g, e| g.kinematics(q, &e.full, out));
        }
        self.lock().kinematics(q, qd, out);
    }
    fn dependent_speeds(&self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        if self.constrained() {
            self.with_full(t, q, qd, |_, e| {
                for (o, &k) in out.iter_mut().zip(&e.dep) {
                    *o = e.full[k];
                }
            });
        }
    }
    fn constraint_forces(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        u: &[f64],
        out: &mut [f64],
    ) {
        if !self.constrained() {
            return;
        }
        self.with_full(t, q, qd, |g, e| {
            let n = e.full.len();
            let (mut m, mut f) = (vec![0.0; n * n], vec![0.0; n]);
            g.mass_matrix_and_forcing(t, q, &e.full, u, &mut m, &mut f);
            let acc = e.full_rates(qdd);
            // λ = B_D⁻ᵀ (M u̇ − f)_D.
            let r: Vec<f64> = (e.dep.iter())
                .map(|&k| (0..n).map(|l| m[k * n + l] * acc[l]).sum::<f64>() - f[k])
                .collect();
            for (i, o) in out.iter_mut().enumerate() {
                *o = (0..r.len()).map(|j| e.binv[(j, i)] * r[j]).sum();
            }
        });
    }
    fn normalize(&self, q: &mut [f64]) {
        self.lock().normalize(q);
    }
    fn linearization_method(&self) -> &str {
        "numerical (central differences of the generic solver)"
    }
}

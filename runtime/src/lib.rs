//! kanegen-runtime: what the code kanegen emits needs at run time, and nothing more: the
//! traits [`Model`] and [`BoundModel`] that every model implements (generated or served by
//! the numeric solver), the fixed-size solve of the emitted `qdd` ([`linalg`]), the slice
//! adapters of the dynamic API ([`dynamic`]), the formula functions `f64` has no method for
//! ([`formula`]: `sign`, `step`, `ramp`), and [`include_models!`], which brings the models a
//! build script generated with `kanegen-build` into a crate.
//!
//! It has no dependencies, so a program that links generated models compiles only them
//! and this crate.

pub mod dynamic;
pub mod formula;
pub mod linalg;

/// A model usable at run time: a generated one (an entry of a registry `MODELS`) or one served by
/// another solver (the root package's generic solver implements it too).
///
/// The names a model returns live as long as the model; the generated models return
/// `'static` data, so through `&'static dyn Model` (what `MODELS` and `find` give)
/// they are `'static`.
pub trait Model: Sync + Send {
    /// Name (file stem of its YAML).
    fn name(&self) -> &str;
    /// Its YAML file (workspace-relative for the generated models).
    fn origin(&self) -> &str;
    /// Description from the model file.
    fn description(&self) -> &str;
    /// The model file's text.
    fn source(&self) -> &str;
    /// Coordinate names, in model order.
    fn coordinates(&self) -> &[&str];
    /// Generalized speed names, in model order: the `qd` of every evaluation. A speed
    /// that is a coordinate's rate is named as its coordinate; by default every speed is
    /// (then `qd` is `q̇`).
    fn speeds(&self) -> &[&str] {
        self.coordinates()
    }
    /// The speeds that nonholonomic constraints make dependent (not part of `qd`; see
    /// [`BoundModel::dependent_speeds`]); none by default.
    fn dependent_speeds(&self) -> &[&str] {
        &[]
    }
    /// Parameter names.
    fn parameters(&self) -> &[&str];
    /// Default parameter values, in [`Model::parameters`] order.
    fn default_parameters(&self) -> Vec<f64>;
    /// Input names.
    fn inputs(&self) -> &[&str];
    /// Named points.
    fn points(&self) -> &[&str];
    /// Bodies, the ground excluded.
    fn bodies(&self) -> &[&str];
    /// Binds parameter values (in [`Model::parameters`] order; panics on a wrong length).
    fn bind(&self, params: &[f64]) -> Box<dyn BoundModel>;
    /// Which solver serves the model: `"generated"` (the emitted code of this crate) or
    /// another's name (`"generic"`).
    fn solver(&self) -> &str {
        "generated"
    }
    /// The unit of each coordinate, in [`Model::coordinates`] order (`rad`, `m`, what the
    /// model file's `units` says, or empty when unknown); empty when the model says
    /// nothing of units.
    fn coordinate_units(&self) -> Vec<String> {
        Vec::new()
    }
    /// The unit of each input, in [`Model::inputs`] order (empty when unknown).
    fn input_units(&self) -> Vec<String> {
        Vec::new()
    }
}

/// A `'static` model is a model: a built-in model (`&'static dyn Model`) goes into an
/// `Arc<dyn Model>` beside models of other solvers.
impl<M: Model + ?Sized> Model for &'static M {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn origin(&self) -> &str {
        (**self).origin()
    }
    fn description(&self) -> &str {
        (**self).description()
    }
    fn source(&self) -> &str {
        (**self).source()
    }
    fn coordinates(&self) -> &[&str] {
        (**self).coordinates()
    }
    fn speeds(&self) -> &[&str] {
        (**self).speeds()
    }
    fn dependent_speeds(&self) -> &[&str] {
        (**self).dependent_speeds()
    }
    fn parameters(&self) -> &[&str] {
        (**self).parameters()
    }
    fn default_parameters(&self) -> Vec<f64> {
        (**self).default_parameters()
    }
    fn inputs(&self) -> &[&str] {
        (**self).inputs()
    }
    fn points(&self) -> &[&str] {
        (**self).points()
    }
    fn bodies(&self) -> &[&str] {
        (**self).bodies()
    }
    fn bind(&self, params: &[f64]) -> Box<dyn BoundModel> {
        (**self).bind(params)
    }
    fn solver(&self) -> &str {
        (**self).solver()
    }
    fn coordinate_units(&self) -> Vec<String> {
        (**self).coordinate_units()
    }
    fn input_units(&self) -> Vec<String> {
        (**self).input_units()
    }
}

/// A model with bound parameters. Slices must have the model's sizes (`n_q`
/// coordinates `q`, `n_u` speeds `qd` and their rates `qdd`, its inputs `u`, points); a
/// wrong length panics. `qd` are the model's generalized speeds ([`Model::speeds`]): the
/// coordinate rates `q̇` unless the model chooses others (body angular velocities,
/// quaternions), and then [`BoundModel::kinematics`] gives `q̇`; the mass matrix, the
/// forcing and `qdd` are those of `M(q) u̇ = f(q, u, t)`.
pub trait BoundModel: Send + Sync {
    /// The model.
    fn model(&self) -> &dyn Model;
    /// Mass matrix, row-major, `n_u × n_u`.
    fn mass_matrix(&self, q: &[f64], out: &mut [f64]);
    /// Mass matrix (row-major) and forcing together, sharing their common terms.
    fn dynamics(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        u: &[f64],
        m_out: &mut [f64],
        f_out: &mut [f64],
    );
    /// Forcing vector.
    fn forcing(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]);
    /// The speeds' rates (the coordinate accelerations when the speeds are the rates).
    fn qdd(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]);
    /// Kinetic energy.
    fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64;
    /// Potential energy (springs, gravity).
    fn potential_energy(&self, q: &[f64]) -> f64;
    /// Positions of the named points in ground coordinates.
    fn point_positions(&self, q: &[f64], out: &mut [[f64; 3]]);
    /// Velocities of the named points in the ground frame.
    fn point_velocities(&self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]);
    /// Angular velocities of the bodies (ground excluded) in the ground frame.
    fn body_angular_velocities(&self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]);
    /// Rotation matrices `R_N←body` of the bodies (ground excluded).
    fn body_rotations(&self, q: &[f64], out: &mut [[[f64; 3]; 3]]);
    /// Accelerations of the named points in the ground frame, given `q̈`.
    fn point_accelerations(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [[f64; 3]]);
    /// Input matrix `∂f/∂u` (row-major `n_u × n_inputs`): how the inputs enter `M q̈ = f`.
    fn input_matrix(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]);
    /// Jacobians of the residual `r = M(q) q̈ − f(q, q̇, t, u)` at a state and accelerations:
    /// `K = ∂r/∂q` (row-major `n_u × n_q`) and `C = ∂r/∂q̇` (`n_u × n_u`, with respect to
    /// the speeds). Small motions about the state obey `M δq̈ + C δq̇ + K δq = 0` when the
    /// speeds are the rates.
    #[allow(
        clippy::too_many_arguments,
        reason = "the state, its accelerations and two outputs"
    )]
    fn linearization(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        u: &[f64],
        k_out: &mut [f64],
        c_out: &mut [f64],
    );
    /// The generalized force of the force elements written on each coordinate (its
    /// springs, dampers, modal stiffness and `forces` entries), without the loads on
    /// bodies, gravity and the inertia terms; length `n_u` (one per speed).
    fn coordinate_forces(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]);
    /// The kinematic equations `q̇ = N(q) qd`: each coordinate's rate (length `n_q`) from
    /// the speeds. The default, for a model whose speeds are its rates, copies `qd`.
    fn kinematics(&self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let _ = q;
        out.copy_from_slice(qd);
    }
    /// The dependent speeds of the nonholonomic constraints ([`Model::dependent_speeds`])
    /// at a state. The default (no constraints) writes nothing.
    fn dependent_speeds(&self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let _ = (t, q, qd, out);
    }
    /// The constraint forces `λ` of the nonholonomic constraints (`M u̇ = f + Bᵀ λ` in
    /// all speeds), given the independent speeds' rates `qdd`. The default writes nothing.
    #[allow(
        clippy::too_many_arguments,
        reason = "the state, its accelerations and the output"
    )]
    fn constraint_forces(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        u: &[f64],
        out: &mut [f64],
    ) {
        let _ = (t, q, qd, qdd, u, out);
    }
    /// Brings the coordinates back to their constraints after an integration step: each
    /// unit quaternion to unit length (a zero one, as all-zero coordinates give, to the
    /// identity). The default does nothing.
    fn normalize(&self, q: &mut [f64]) {
        let _ = q;
    }
    /// How [`BoundModel::linearization`] forms the Jacobians (for reports).
    fn linearization_method(&self) -> &str {
        "generated (symbolic Jacobians)"
    }
}

/// Includes the models that `kanegen_build` generated in this crate's build script: one
/// module per model file (`pendulum` for `models/pendulum.yaml`), the registry `MODELS`
/// and `find(name)`. Use it once, at the place the modules should live (the crate root or
/// a module of their own).
///
/// ```ignore
/// // build.rs: kanegen_build::models("models").generate();
/// kanegen_runtime::include_models!();
/// let b = pendulum::Bound::new(pendulum::Params::default());
/// ```
#[macro_export]
macro_rules! include_models {
    () => {
        include!(concat!(env!("OUT_DIR"), "/kanegen_models.rs"));
    };
}

//! The model's implementations of the runtime's dynamic traits `::kanegen_runtime::Model` and
//! `::kanegen_runtime::BoundModel` (defined in `kanegen-runtime`): the same text for every model.

/// `ModelImpl`, its registry entry `MODEL`, and the `impl ::kanegen_runtime::Model` and
/// `impl BoundModel` blocks, which forward to the emitted functions. Everything here
/// follows the two traits; change it together with them.
pub fn trait_impls() -> &'static str {
    r#"/// The model, for use by name through [`::kanegen_runtime::Model`].
pub struct ModelImpl;

/// The model's entry in the registry.
pub static MODEL: ModelImpl = ModelImpl;

impl ::kanegen_runtime::Model for ModelImpl {
    fn name(&self) -> &'static str {
        NAME
    }
    fn origin(&self) -> &'static str {
        ORIGIN
    }
    fn description(&self) -> &'static str {
        DESCRIPTION
    }
    fn source(&self) -> &'static str {
        SOURCE
    }
    fn coordinates(&self) -> &'static [&'static str] {
        &COORDINATES
    }
    fn speeds(&self) -> &'static [&'static str] {
        &SPEEDS
    }
    fn dependent_speeds(&self) -> &'static [&'static str] {
        &DEPENDENT_SPEEDS
    }
    fn parameters(&self) -> &'static [&'static str] {
        &PARAMETERS
    }
    fn default_parameters(&self) -> Vec<f64> {
        Params::default().to_array().to_vec()
    }
    fn inputs(&self) -> &'static [&'static str] {
        &INPUTS
    }
    fn points(&self) -> &'static [&'static str] {
        &POINTS
    }
    fn bodies(&self) -> &'static [&'static str] {
        &BODIES
    }
    fn bind(&self, params: &[f64]) -> Box<dyn BoundModel> {
        Box::new(Bound::new(Params::from_array(::kanegen_runtime::dynamic::fixed(params))))
    }
    fn coordinate_units(&self) -> Vec<String> {
        COORDINATE_UNITS.iter().map(|u| (*u).to_owned()).collect()
    }
    fn input_units(&self) -> Vec<String> {
        INPUT_UNITS.iter().map(|u| (*u).to_owned()).collect()
    }
}

impl BoundModel for Bound {
    fn model(&self) -> &'static dyn ::kanegen_runtime::Model {
        &MODEL
    }
    fn mass_matrix(&self, q: &[f64], out: &mut [f64]) {
        ::kanegen_runtime::dynamic::matrix_out(&mass_matrix(self, ::kanegen_runtime::dynamic::fixed(q)), out);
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
        let (m, f) = dynamics(
            self,
            t,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
            ::kanegen_runtime::dynamic::fixed(u),
        );
        ::kanegen_runtime::dynamic::matrix_out(&m, m_out);
        f_out.copy_from_slice(&f);
    }
    fn forcing(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        let f = forcing(
            self,
            t,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
            ::kanegen_runtime::dynamic::fixed(u),
        );
        out.copy_from_slice(&f);
    }
    fn qdd(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        let a = qdd(
            self,
            t,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
            ::kanegen_runtime::dynamic::fixed(u),
        );
        out.copy_from_slice(&a);
    }
    fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        kinetic_energy(self, ::kanegen_runtime::dynamic::fixed(q), ::kanegen_runtime::dynamic::fixed(qd))
    }
    fn potential_energy(&self, q: &[f64]) -> f64 {
        potential_energy(self, ::kanegen_runtime::dynamic::fixed(q))
    }
    fn point_positions(&self, q: &[f64], out: &mut [[f64; 3]]) {
        out.copy_from_slice(&point_positions(self, ::kanegen_runtime::dynamic::fixed(q)));
    }
    fn point_velocities(&self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]) {
        out.copy_from_slice(&point_velocities(
            self,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
        ));
    }
    fn body_angular_velocities(&self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]) {
        out.copy_from_slice(&body_angular_velocities(
            self,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
        ));
    }
    fn body_rotations(&self, q: &[f64], out: &mut [[[f64; 3]; 3]]) {
        out.copy_from_slice(&body_rotations(self, ::kanegen_runtime::dynamic::fixed(q)));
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
        let (k, c) = linearization(
            self,
            t,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
            ::kanegen_runtime::dynamic::fixed(qdd),
            ::kanegen_runtime::dynamic::fixed(u),
        );
        ::kanegen_runtime::dynamic::matrix_out(&k, k_out);
        ::kanegen_runtime::dynamic::matrix_out(&c, c_out);
    }
    fn input_matrix(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        let m = input_matrix(
            self,
            t,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
            ::kanegen_runtime::dynamic::fixed(u),
        );
        assert_eq!(out.len(), NU * NI, "input matrix output needs {} values", NU * NI);
        for (i, row) in m.iter().enumerate() {
            out[i * NI..(i + 1) * NI].copy_from_slice(row);
        }
    }
    fn point_accelerations(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [[f64; 3]]) {
        let a = point_accelerations(
            self,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
            ::kanegen_runtime::dynamic::fixed(qdd),
        );
        out.copy_from_slice(&a);
    }
    fn kinematics(&self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&kinematics(
            self,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
        ));
    }
    fn dependent_speeds(&self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&dependent_speeds(
            self,
            t,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
        ));
    }
    fn constraint_forces(&self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], u: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&constraint_forces(
            self,
            t,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
            ::kanegen_runtime::dynamic::fixed(qdd),
            ::kanegen_runtime::dynamic::fixed(u),
        ));
    }
    fn normalize(&self, q: &mut [f64]) {
        let mut v = *::kanegen_runtime::dynamic::fixed::<NQ>(q);
        normalize(self, &mut v);
        q.copy_from_slice(&v);
    }
    fn linearization_method(&self) -> &str {
        LINEARIZATION_METHOD
    }
    fn coordinate_forces(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&coordinate_forces(
            self,
            t,
            ::kanegen_runtime::dynamic::fixed(q),
            ::kanegen_runtime::dynamic::fixed(qd),
            ::kanegen_runtime::dynamic::fixed(u),
        ));
    }
}
"#
}

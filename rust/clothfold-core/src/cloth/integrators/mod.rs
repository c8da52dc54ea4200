//! The time-stepping methods: what they share ([`substep`]), the choice and the method built for
//! a run ([`method`]), XPBD, projective dynamics (with its sparse Cholesky), implicit Euler (with
//! its conjugate gradients) and symplectic Euler.

pub mod cg;
pub mod implicit;
pub mod method;
pub mod projective_dynamics;
pub mod sparse_cholesky;
pub mod substep;
pub mod symplectic;
pub mod xpbd;

pub use method::{Integrator, Stepper};
pub use projective_dynamics::ProjectiveDynamicsSettings;
pub use substep::{Scratch, State, Substep};
pub use xpbd::XpbdSettings;

//! The choice of time-stepping method with its settings ([`Integrator`]), and the method built
//! for one run, owning its state ([`Stepper`]).

use crate::cloth::integrators::cg;
use crate::cloth::integrators::implicit;
use crate::cloth::integrators::projective_dynamics::{self, ProjectiveDynamicsSettings};
use crate::cloth::integrators::substep::{Collide, Scratch, State, Substep};
use crate::cloth::integrators::symplectic::Symplectic;
use crate::cloth::integrators::xpbd::{Xpbd, XpbdSettings};
use crate::cloth::model::mesh::Mesh;
use crate::cloth::model::springs::Spring;
use crate::error::Result;

/// The time-stepping method and its settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Extended position-based dynamics with one Gauss–Seidel sweep per substep ("small steps",
    /// Macklin et al. 2016 and 2019) and long-range attachments: the production method.
    Xpbd(XpbdSettings),
    /// Explicit symplectic (semi-implicit) Euler on the force model: the reference for
    /// validation; needs steps well below the springs' period.
    SymplecticEuler,
    /// Projective dynamics / fast mass-spring (Liu et al. 2013): implicit Euler by local–global
    /// iterations with a prefactored sparse Cholesky
    /// ([`crate::cloth::integrators::projective_dynamics`]).
    ProjectiveDynamics(ProjectiveDynamicsSettings),
    /// Implicit (backward) Euler linearised once per substep, solved by filtered, preconditioned
    /// conjugate gradients (Baraff & Witkin 1998, [`crate::cloth::integrators::implicit`]).
    Implicit(cg::Settings),
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Xpbd(XpbdSettings::default())
    }
}

impl Integrator {
    /// Checks the method's settings.
    pub fn validate(&self) -> Result<()> {
        match self {
            Integrator::Xpbd(_) | Integrator::SymplecticEuler => Ok(()),
            Integrator::ProjectiveDynamics(s) => s.validate(),
            Integrator::Implicit(s) => s.validate(),
        }
    }
}

/// A method built for one run: its prepared springs, factors and buffers.
pub enum Stepper {
    /// XPBD constraints and tethers.
    Xpbd(Xpbd),
    /// The force model of the explicit reference.
    SymplecticEuler(Symplectic),
    /// The prefactored global step.
    ProjectiveDynamics(projective_dynamics::Solver),
    /// The linearised system and its CG.
    Implicit(implicit::Solver),
}

impl Stepper {
    /// Builds `integrator` for `springs` on `mesh` (whose `edges` are `(i, j, rest length)`)
    /// and step length `h`, nothing held.
    pub fn new(
        integrator: &Integrator,
        mesh: &Mesh,
        springs: &[Spring],
        edges: &[(usize, usize, f64)],
        h: f64,
    ) -> Result<Stepper> {
        Ok(match *integrator {
            Integrator::Xpbd(settings) => {
                Stepper::Xpbd(Xpbd::new(mesh, springs, edges, h, settings))
            }
            Integrator::SymplecticEuler => {
                Stepper::SymplecticEuler(Symplectic::new(springs, &mesh.mass))
            }
            Integrator::ProjectiveDynamics(s) => Stepper::ProjectiveDynamics(
                projective_dynamics::Solver::new(springs, &mesh.mass, h, s.iterations)?,
            ),
            Integrator::Implicit(s) => {
                Stepper::Implicit(implicit::Solver::new(springs, &mesh.mass, s))
            }
        })
    }

    /// Adapts to a new set of held particles: `w` the inverse masses (0 for a held particle),
    /// `anchors` the held particles in the grasps' order.
    pub fn hold(&mut self, w: &[f64], anchors: &[usize]) -> Result<()> {
        match self {
            Stepper::Xpbd(s) => s.hold(w, anchors),
            Stepper::SymplecticEuler(_) | Stepper::Implicit(_) => {}
            Stepper::ProjectiveDynamics(s) => s.set_inverse_masses(w)?,
        }
        Ok(())
    }

    /// One substep.
    pub fn step(
        &mut self,
        sub: &Substep<'_>,
        state: &mut State,
        scratch: &mut Scratch,
        collide: &mut Collide<'_>,
    ) {
        match self {
            Stepper::Xpbd(s) => s.step(sub, state, scratch, collide),
            Stepper::SymplecticEuler(s) => s.step(sub, state, scratch, collide),
            Stepper::ProjectiveDynamics(s) => {
                projective_dynamics::step(s, sub, state, scratch, collide)
            }
            Stepper::Implicit(s) => implicit::step(s, sub, state, scratch, collide),
        }
    }

    /// Conjugate-gradient iterations taken so far (implicit Euler; 0 for the others).
    pub fn cg_iterations(&self) -> usize {
        match self {
            Stepper::Implicit(s) => s.iterations(),
            _ => 0,
        }
    }
}

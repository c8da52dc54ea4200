//! A run of the simulator: its inputs, the holds, the recording, and the loop that ties them to
//! an integrator and the contact stage.

pub mod holds;
pub mod inputs;
pub mod recording;
pub mod run;

pub use inputs::{Cloth, Job, Options, Scene};
pub use recording::{max_structural_strain, SimOutput, Stats};
pub use run::{simulate, simulate_many};

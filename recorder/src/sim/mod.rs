//! The simulated leg backend.

mod hard_stops;
mod leg;
mod plant_process;
mod prng;
mod truth;

pub use hard_stops::HardStops;
pub use leg::{SimEncoders, SimLeg, SimOffSwitch, SimPins, VirtualClock};
pub use plant_process::{PLANT_PROTOCOL_VERSION, PlantHello, PlantProcess};
pub use prng::Prng;
pub use truth::{SimOptions, SimTruth};

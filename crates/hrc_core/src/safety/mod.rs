//! The safety layer (ch. 1 motion planner, ref. [51]; §4.4.6): human-robot distances with
//! parry ([`distance`]), the safe set algorithm as a QP with clarabel ([`ssa`]), and an
//! ISO/TS 15066 speed-and-separation monitor ([`ssm`]).

pub mod distance;
pub mod ssa;
pub mod ssm;

pub use distance::{Capsules, DistanceResult, PairDistance};
pub use ssa::{SafetyController, SsaConfig, SsaStep};
pub use ssm::{SeparationMonitor, SsmConfig, SsmState, SsmVerdict};

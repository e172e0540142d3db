//! Synthetic demonstrators: a participant is a set of motion habits (traits) and a rule for
//! changing them after seeing the feasibility of a demonstration.
//!
//! **The model.** A person inserts the pipette as the paper describes: from the randomised
//! start pose they (optionally) snap the pipette upright (`start_snap_fraction` of the start
//! rotation in `style.snap_secs`), then move the grip along one smooth path: straight towards a
//! hover point above the vial, blended without stopping into the vertical descent through the
//! rim to the insertion depth. The speed along the path follows the hand's acceleration and is
//! capped at `haste` times the robot's TCP speed limit during the transport and at the
//! (haste-scaled) approach and insertion speeds near the vial. The rotation turns upright over
//! the transport (all but `style.rotation_lag_fraction`, which they servo away near the vial)
//! with a wrist excursion of `rotation_excursion_deg` on the way. The hover point
//! carries an aim error (`aim_error_m`), which they servo away on the way down with time
//! constant `correction_secs` (short = abrupt; `style.correction_overshoot` makes it overshoot). Physiological tremor (6–11 Hz) is added on top.
//! Every demonstration draws its actual traits around the current ones (`variability`).
//!
//! What the robot cannot follow, and so what the feasibility can flag: speeds above the TCP
//! limits (haste, abrupt corrections, the start snap: a person turns the wrist far faster
//! than 0.6 rad/s), and rotations beyond the bench's angle limits (excursions).
//!
//! **Infeasible in space** (`habits.rs`): a participant file's `[injected_habits]` (none in the
//! shipped files) and the weighting experiment inject one habit per demonstration into one
//! phase: the wrist past its angle limit, the hand out of the workspace, a jump, a flick above
//! the acceleration limit, or a feasible pause as the control. The rows it changes carry its
//! kind as a ground-truth tag ([`HandMotion::habit_tags`]).
//!
//! **Adaptation** (only with feedback). After a demonstration the person is shown w_t along
//! the path. They attribute the low-feasibility steps to what they were doing then (the phase
//! of the motion) and, where the view says which axes failed, to translation or rotation.
//! Each trait moves towards the participant's `best` value by
//! `learning_rate * min(1, infeasibility / infeasibility_scale)` of the remaining distance,
//! where infeasibility = mean(1 - w) over the steps of its phase. **Without feedback** nothing
//! tells them what the robot cannot do: they drift back to their habits by
//! `habit_return_per_demo` of the distance per demonstration (this is what makes an order
//! with feedback first still show the effect, and is an assumption of this model).

mod adaptation;
mod config;
mod habits;
mod motion;
mod participant;
mod phase;
pub mod recorded;
#[cfg(test)]
mod tests;

pub use config::{Adaptation, ParticipantConfig, SHIPPED_PARTICIPANTS, Style, Traits};
pub use habits::{HabitKind, HabitSizes, InjectedHabits, Injection, InjectionPhase};
pub use motion::{HandMotion, MotionPhase};
pub use participant::Participant;
pub use recorded::inject_into_recorded;

//! The pipette-insertion task: start poses, the pipette held in the gripper (or the interface),
//! and the success test.
//!
//! Frames: everything is in the workspace frame. The pipette hangs from the grip (the TCP, or
//! the interface's fingers) along the tool axis, which is `rotation * -z` (the tool points down
//! at zero rotation). The *pipette pose* of the paper's 12-D state is the pose of its tip: the
//! tip position and the pipette's rotation (grasp tilt included).
//!
//! Success, checked at every control step on the tip position:
//! * the tip crosses the rim plane inside the opening with `tip_radius_m` of clearance,
//! * while below the rim it stays clear of the wall,
//! * it reaches `insertion_depth_m` below the rim with the pipette axis within `max_tilt_deg`
//!   of vertical,
//! * within `episode_steps` control steps.
//!
//! Crossing the rim plane outside the opening (hitting the rim or missing the vial), touching
//! the wall, arriving too tilted or running out of time are failures, each with its reason.

use glam::{DQuat, DVec2, DVec3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::config::{BenchConfig, SceneConfig, TaskConfig};
use crate::pose::Pose;

/// How the pipette sits in the gripper for one episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GraspOffset {
    /// Extra length from the grip to the tip (positive: the tip is further out), metres.
    pub along_axis_m: f64,
    /// Tilt of the pipette relative to the tool axis, in the tool frame.
    pub tilt: DQuat,
}

impl GraspOffset {
    /// The nominal grasp: no offset, no tilt.
    pub const NOMINAL: Self = Self {
        along_axis_m: 0.0,
        tilt: DQuat::IDENTITY,
    };
}

/// Where a trial or a demonstration starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TaskStart {
    /// TCP (or interface) pose at the start.
    pub pose: Pose,
    /// How the pipette is held.
    pub grasp: GraspOffset,
}

/// The task scene with its geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskScene {
    /// Scene geometry.
    pub scene: SceneConfig,
    /// Task parameters.
    pub task: TaskConfig,
}

impl TaskScene {
    /// The scene of a bench configuration.
    pub fn new(cfg: &BenchConfig) -> Self {
        Self {
            scene: cfg.scene.clone(),
            task: cfg.task.clone(),
        }
    }

    /// Height of the rim plane, metres (workspace z).
    pub fn rim_z_m(&self) -> f64 {
        self.scene.vial_base_m[2] + self.scene.vial_height_m
    }

    /// Centre of the vial opening (on the rim plane).
    pub fn opening_centre_m(&self) -> DVec3 {
        DVec3::new(
            self.scene.vial_base_m[0],
            self.scene.vial_base_m[1],
            self.rim_z_m(),
        )
    }

    /// Largest distance of the tip centre from the vial axis that clears the opening, metres.
    pub fn clearance_radius_m(&self) -> f64 {
        0.5 * self.scene.vial_opening_diameter_m - self.task.tip_radius_m
    }

    /// A random start of a policy trial: position in the start area, orientation within the
    /// jitter about each axis, and a random grasp.
    pub fn random_start(&self, rng: &mut impl Rng) -> TaskStart {
        self.random_start_spread(rng, 1.0)
    }

    /// A random start of a demonstration: the demonstrators are asked to start from diverse
    /// poses (the paper), i.e. from the start area widened by `task.demonstration_start_spread`.
    pub fn random_demonstration_start(&self, rng: &mut impl Rng) -> TaskStart {
        self.random_start_spread(rng, self.task.demonstration_start_spread)
    }

    fn random_start_spread(&self, rng: &mut impl Rng, spread: f64) -> TaskStart {
        let t = &self.task;
        let j = t.start_position_jitter_m * spread;
        let r = t.start_rotation_jitter_deg.to_radians() * spread;
        let mut u = |a: f64| if a > 0.0 { rng.random_range(-a..=a) } else { 0.0 };
        let position = DVec3::from_array(t.start_area_centre_m) + DVec3::new(u(j), u(j), u(j));
        let euler = DVec3::new(u(r), u(r), u(r));
        let along = u(t.grasp_offset_along_axis_m);
        let g = t.grasp_tilt_deg.to_radians();
        let tilt = DQuat::from_rotation_x(u(g)) * DQuat::from_rotation_y(u(g));
        TaskStart {
            pose: Pose::from_position_euler(position, euler),
            grasp: GraspOffset {
                along_axis_m: along,
                tilt,
            },
        }
    }

    /// The pipette-tip pose for a grip pose and a grasp.
    pub fn pipette_pose(&self, grip: &Pose, grasp: &GraspOffset) -> Pose {
        let rotation = (grip.rotation * grasp.tilt).normalize();
        let length = self.scene.pipette_length_m + grasp.along_axis_m;
        Pose {
            position_m: grip.position_m + rotation * DVec3::NEG_Z * length,
            rotation,
        }
    }

    /// The grip pose that puts the tip at `tip_m` with the pipette rotation `rotation` (the
    /// inverse of [`TaskScene::pipette_pose`]).
    pub fn grip_for_tip(&self, tip_m: DVec3, rotation: DQuat, grasp: &GraspOffset) -> Pose {
        let pipette_rotation = (rotation * grasp.tilt).normalize();
        let length = self.scene.pipette_length_m + grasp.along_axis_m;
        Pose {
            position_m: tip_m - pipette_rotation * DVec3::NEG_Z * length,
            rotation,
        }
    }

    /// Tilt of the pipette axis from vertical, radians.
    pub fn tilt_rad(pipette: &Pose) -> f64 {
        (pipette.rotation * DVec3::NEG_Z).angle_between(DVec3::NEG_Z)
    }

    /// A monitor of one episode (a timeout after `task.episode_steps` control steps).
    pub fn monitor(&self) -> InsertionMonitor {
        InsertionMonitor {
            step_limit: Some(self.task.episode_steps),
            scene: self.clone(),
            previous_tip_m: None,
            inside: false,
            steps: 0,
            outcome: None,
            max_depth_m: 0.0,
        }
    }

    /// The insertion monitor's verdict on a demonstrated pipette path (unwrapped 6-D tip poses,
    /// one per control step): `None` when it never decided (never reached the rim plane).
    pub fn check_demonstration(&self, pipette: &[crate::pose::Pose6]) -> Option<Outcome> {
        let mut m = self.demonstration_monitor();
        for p in pipette {
            let Ok(pose) = Pose::from_pose6(p) else { continue };
            if m.update(&pose).is_some() {
                break;
            }
        }
        m.outcome().cloned()
    }

    /// A monitor of a demonstration: the same success test, no timeout (a person takes as
    /// long as they take; the recording has its own time limit).
    pub fn demonstration_monitor(&self) -> InsertionMonitor {
        InsertionMonitor {
            step_limit: None,
            ..self.monitor()
        }
    }
}

/// How an episode ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// Inserted to depth, upright enough.
    Success {
        /// Control steps it took.
        steps: usize,
    },
    /// The tip crossed the rim plane outside the opening.
    MissedOpening {
        /// Distance of the crossing from the vial axis, metres.
        distance_m: f64,
    },
    /// Below the rim, the tip touched the wall.
    TouchedWall {
        /// Distance from the axis when it did, metres.
        distance_m: f64,
    },
    /// At depth, but tilted more than allowed.
    TooTilted {
        /// The tilt, degrees.
        tilt_deg: f64,
    },
    /// Ran out of steps.
    Timeout {
        /// Deepest the tip got below the rim, metres (0 if it never entered).
        max_depth_m: f64,
    },
    /// The safety layer refused a command (non-finite, say) and stopped the arm.
    SafetyStop {
        /// Control step at which it stopped.
        step: usize,
    },
}

impl Outcome {
    /// True for a success.
    pub fn is_success(&self) -> bool {
        matches!(self, Self::Success { .. })
    }

    /// Which kind of outcome, without its numbers.
    pub fn kind(&self) -> OutcomeKind {
        match self {
            Self::Success { .. } => OutcomeKind::Success,
            Self::MissedOpening { .. } => OutcomeKind::MissedOpening,
            Self::TouchedWall { .. } => OutcomeKind::TouchedWall,
            Self::TooTilted { .. } => OutcomeKind::TooTilted,
            Self::Timeout { .. } => OutcomeKind::Timeout,
            Self::SafetyStop { .. } => OutcomeKind::SafetyStop,
        }
    }

    /// A short label for tables (its kind's id).
    pub fn label(&self) -> &'static str {
        self.kind().as_str()
    }
}

/// The kind of an [`Outcome`]: what the store, the exports and the tables keep of an insertion
/// verdict. Its id ([`OutcomeKind::as_str`]) is stable across files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeKind {
    /// Inserted to depth, upright enough.
    Success,
    /// Crossed the rim plane outside the opening.
    MissedOpening,
    /// Touched the wall below the rim.
    TouchedWall,
    /// At depth but tilted.
    TooTilted,
    /// Ran out of steps.
    Timeout,
    /// Stopped by the safety layer.
    SafetyStop,
}

impl OutcomeKind {
    /// Every kind.
    pub const ALL: [Self; 6] = [
        Self::Success,
        Self::MissedOpening,
        Self::TouchedWall,
        Self::TooTilted,
        Self::Timeout,
        Self::SafetyStop,
    ];

    /// The stable id ("success", "missed_opening", ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Success => "success",
            Self::MissedOpening => "missed_opening",
            Self::TouchedWall => "touched_wall",
            Self::TooTilted => "too_tilted",
            Self::Timeout => "timeout",
            Self::SafetyStop => "safety_stop",
        }
    }

    /// The kind of an id, `None` for an unknown one.
    pub fn parse(id: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == id)
    }

    /// True for a success.
    pub fn is_success(self) -> bool {
        self == Self::Success
    }
}

/// Follows the pipette tip through an episode and decides success or failure.
#[derive(Debug, Clone)]
pub struct InsertionMonitor {
    scene: TaskScene,
    step_limit: Option<usize>,
    previous_tip_m: Option<DVec3>,
    inside: bool,
    steps: usize,
    outcome: Option<Outcome>,
    max_depth_m: f64,
}

impl InsertionMonitor {
    /// Feed the pipette pose after a control step; returns the outcome once decided (and
    /// keeps returning it).
    pub fn update(&mut self, pipette: &Pose) -> Option<&Outcome> {
        if self.outcome.is_some() {
            return self.outcome.as_ref();
        }
        let tip = pipette.position_m;
        let rim = self.scene.rim_z_m();
        let axis = DVec2::new(self.scene.scene.vial_base_m[0], self.scene.scene.vial_base_m[1]);
        let clearance = self.scene.clearance_radius_m();
        let radial = |p: DVec3| (DVec2::new(p.x, p.y) - axis).length();
        if let Some(prev) = self.previous_tip_m {
            if !self.inside && prev.z > rim && tip.z <= rim {
                // Where the segment prev -> tip crosses the rim plane.
                let s = (prev.z - rim) / (prev.z - tip.z).max(1e-12);
                let crossing = prev.lerp(tip, s);
                let d = radial(crossing);
                if d <= clearance {
                    self.inside = true;
                } else {
                    self.outcome = Some(Outcome::MissedOpening { distance_m: d });
                }
            } else if self.inside && tip.z > rim {
                // Pulled back out: it may try again.
                self.inside = false;
            }
        } else if tip.z <= rim {
            // Starting below the rim plane: only inside the opening counts as inside.
            let d = radial(tip);
            if d <= clearance {
                self.inside = true;
            } else {
                self.outcome = Some(Outcome::MissedOpening { distance_m: d });
            }
        }
        if self.outcome.is_none() && self.inside {
            let d = radial(tip);
            let depth = rim - tip.z;
            self.max_depth_m = self.max_depth_m.max(depth);
            if d > clearance {
                self.outcome = Some(Outcome::TouchedWall { distance_m: d });
            } else if depth >= self.scene.task.insertion_depth_m {
                let tilt = TaskScene::tilt_rad(pipette).to_degrees();
                self.outcome = Some(if tilt <= self.scene.task.max_tilt_deg {
                    Outcome::Success {
                        steps: self.steps + 1,
                    }
                } else {
                    Outcome::TooTilted { tilt_deg: tilt }
                });
            }
        }
        self.previous_tip_m = Some(tip);
        self.steps += 1;
        if self.outcome.is_none() && self.step_limit.is_some_and(|limit| self.steps >= limit) {
            self.outcome = Some(Outcome::Timeout {
                max_depth_m: self.max_depth_m,
            });
        }
        self.outcome.as_ref()
    }

    /// The outcome so far.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// Steps fed so far.
    pub fn steps(&self) -> usize {
        self.steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> TaskScene {
        TaskScene::new(&BenchConfig::default_sim())
    }

    fn upright_tip(x: f64, y: f64, z: f64) -> Pose {
        Pose {
            position_m: DVec3::new(x, y, z),
            rotation: DQuat::IDENTITY,
        }
    }

    /// Lower the tip 2 mm per step from 30 mm above the rim at (centre + dx, rotation) until
    /// the monitor decides.
    fn descend(s: &TaskScene, dx_m: f64, rotation: DQuat) -> Option<Outcome> {
        let c = s.opening_centre_m();
        let mut m = s.monitor();
        (0..40).find_map(|k| {
            let tip = Pose {
                position_m: DVec3::new(c.x + dx_m, c.y, c.z + 0.03 - 0.002 * k as f64),
                rotation,
            };
            m.update(&tip).cloned()
        })
    }

    #[test]
    fn straight_insertion_succeeds_and_rim_hit_fails() {
        let s = scene();
        let out = descend(&s, 0.002, DQuat::IDENTITY);
        assert!(matches!(out, Some(Outcome::Success { .. })), "{out:?}");
        let out = descend(&s, 0.009, DQuat::IDENTITY);
        assert!(matches!(out, Some(Outcome::MissedOpening { .. })), "{out:?}");
    }

    #[test]
    fn tilted_arrival_and_timeout_fail() {
        let s = scene();
        let c = s.opening_centre_m();
        let out = descend(&s, 0.0, DQuat::from_rotation_x(10f64.to_radians()));
        assert!(matches!(out, Some(Outcome::TooTilted { .. })), "{out:?}");
        let mut m = s.monitor();
        let mut last = None;
        for _ in 0..s.task.episode_steps {
            last = m.update(&upright_tip(c.x, c.y, c.z + 0.05)).cloned();
        }
        assert!(matches!(last, Some(Outcome::Timeout { .. })), "{last:?}");
    }

    #[test]
    fn pipette_pose_and_grip_for_tip_are_inverse() {
        let s = scene();
        let mut rng = rand::rng();
        for _ in 0..50 {
            let st = s.random_start(&mut rng);
            let tip = s.pipette_pose(&st.pose, &st.grasp);
            let back = s.grip_for_tip(tip.position_m, st.pose.rotation, &st.grasp);
            assert!(back.distance_m(&st.pose) < 1e-12);
            let e = st.pose.euler_xyz_rad();
            assert!(e.abs().max_element() <= s.task.start_rotation_jitter_deg.to_radians() + 1e-9);
        }
        // Nominal grasp, zero rotation: the tip hangs straight down by the pipette length.
        let tip = s.pipette_pose(&Pose::IDENTITY, &GraspOffset::NOMINAL);
        assert!((tip.position_m.z + s.scene.pipette_length_m).abs() < 1e-12);
    }
}

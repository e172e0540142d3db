//! Scoring: the one stage where w is computed. A [`Scorer`] is an IDM/FDM pair with its
//! settings (sigma_w, the residual norm) and the [`Scoring`] that names them: the SHA-256 of both
//! models' weights and settings, so every w it gives says which models made it. The bench's
//! live trail and its score after each take, the study, the app's policies job, the LeRobot
//! import and the experiments all score through [`score_demonstrations`] (or its one-sequence
//! and one-transition forms); nothing else in the workspace can reach the feasibility model.
//!
//! A policy trained on scored demonstrations records their scorings
//! ([`crate::policy::PolicyMeta::trained_on`]), so a report can say when the w it shows and the
//! w a policy learned from came from different models.

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use fabco_hw::{Demonstration, Pose6, RobotTrajectory};

use super::model_set::ModelSetDir;
use crate::dynamics::DynamicsModel;
use crate::error::LearningResult;
use crate::feasibility::{
    FeasibilityModel, FeasibilityReport, FeasibilitySettings, Scoring, SigmaCalibration, TransitionScore,
};

/// An IDM/FDM pair that scores pose sequences, and the [`Scoring`] it stamps on every report.
#[derive(Debug, Clone)]
pub struct Scorer {
    model: FeasibilityModel,
    scoring: Scoring,
    /// The models' digests (IDM, FDM), kept to make scorers with other settings.
    digests: (String, String),
    model_dir: Option<PathBuf>,
}

/// The model set's digest from the IDM's and the FDM's.
fn model_set_sha256(idm: &str, fdm: &str) -> String {
    crate::digest::sha256_hex(format!("idm {idm}\nfdm {fdm}\n").as_bytes())
}

impl Scorer {
    /// A scorer of a trained IDM and FDM (in memory, or read from a folder).
    pub fn new(
        idm: DynamicsModel,
        fdm: DynamicsModel,
        settings: FeasibilitySettings,
    ) -> LearningResult<Self> {
        let digests = (idm.sha256()?, fdm.sha256()?);
        let model = FeasibilityModel::new(idm, fdm, settings)?;
        Ok(Self {
            scoring: Scoring {
                model_set_sha256: model_set_sha256(&digests.0, &digests.1),
                sigma_w: settings.sigma_w,
                norm: settings.norm,
            },
            model,
            digests,
            model_dir: None,
        })
    }

    /// The scorer of the model set in `dir`, loaded on `device`.
    pub fn load(dir: &ModelSetDir, settings: FeasibilitySettings, device: &Device) -> LearningResult<Self> {
        let (idm, fdm) = dir.load_models(device)?;
        let mut s = Self::new(idm, fdm, settings)?;
        s.model_dir = Some(dir.path().to_path_buf());
        Ok(s)
    }

    /// The same models with other settings (another sigma_w or norm): another scoring.
    pub fn with_settings(&self, settings: FeasibilitySettings) -> LearningResult<Self> {
        let model = FeasibilityModel::new(self.model.idm().clone(), self.model.fdm().clone(), settings)?;
        Ok(Self {
            model,
            scoring: Scoring {
                sigma_w: settings.sigma_w,
                norm: settings.norm,
                ..self.scoring.clone()
            },
            digests: self.digests.clone(),
            model_dir: self.model_dir.clone(),
        })
    }

    /// The folder the models were read from (`None`: made in memory).
    pub fn model_dir(&self) -> Option<&Path> {
        self.model_dir.as_deref()
    }

    /// Say that the models are those of `dir` (a set trained here and saved there).
    pub fn with_model_dir(mut self, dir: &Path) -> Self {
        self.model_dir = Some(dir.to_path_buf());
        self
    }

    /// The scoring every report of this scorer carries.
    pub fn scoring(&self) -> &Scoring {
        &self.scoring
    }

    /// SHA-256 of the IDM and of the FDM ([`DynamicsModel::sha256`]).
    pub fn model_digests(&self) -> (&str, &str) {
        (&self.digests.0, &self.digests.1)
    }

    /// sigma_w and the norm.
    pub fn settings(&self) -> FeasibilitySettings {
        self.model.settings
    }

    /// The IDM (its action normalisation is the policies').
    pub fn idm(&self) -> &DynamicsModel {
        self.model.idm()
    }

    /// The FDM.
    pub fn fdm(&self) -> &DynamicsModel {
        self.model.fdm()
    }

    /// w of the newest transition `cur -> next` (with `prev` before it), for a live view: the
    /// same numbers [`score_demonstration`] gives for that transition of the whole sequence.
    pub fn score_transition(
        &self,
        prev: &Pose6,
        cur: &Pose6,
        next: &Pose6,
    ) -> LearningResult<TransitionScore> {
        self.model.score_transition(prev, cur, next)
    }

    /// sigma_w calibrated on the robot's own held-out motion (the module docs of
    /// [`crate::feasibility`] give the rule).
    pub fn calibrate_sigma_w(
        &self,
        robot: &[RobotTrajectory],
        quantile: f64,
        w_at_quantile: f64,
    ) -> LearningResult<SigmaCalibration> {
        self.model.calibrate_sigma_w(robot, quantile, w_at_quantile)
    }
}

/// One pose sequence to score: the interface's poses and, per pose, whether it was tracked
/// (`None`: every pose tracked).
#[derive(Debug, Clone, Copy)]
pub struct PoseSequence<'a> {
    /// The poses, m and rad.
    pub poses: &'a [Pose6],
    /// Tracking flags, one per pose.
    pub tracked: Option<&'a [bool]>,
}

impl<'a> From<&'a Demonstration> for PoseSequence<'a> {
    fn from(d: &'a Demonstration) -> Self {
        Self {
            poses: &d.interface,
            tracked: Some(&d.tracked),
        }
    }
}

/// Score many sequences in one batched pass of the IDM and one of the FDM; every report
/// carries the scorer's [`Scoring`]. A sequence of fewer than 2 poses, a non-finite pose or
/// tracking flags of another length is an error naming the sequence.
pub fn score_demonstrations(
    scorer: &Scorer,
    seqs: &[PoseSequence<'_>],
) -> LearningResult<Vec<FeasibilityReport>> {
    if seqs.is_empty() {
        return Ok(Vec::new());
    }
    let pairs: Vec<(&[Pose6], Option<&[bool]>)> = seqs.iter().map(|s| (s.poses, s.tracked)).collect();
    scorer.model.score_many(&pairs, &scorer.scoring)
}

/// Score one sequence (what the bench does after each take).
pub fn score_demonstration(scorer: &Scorer, seq: PoseSequence<'_>) -> LearningResult<FeasibilityReport> {
    scorer.model.score(seq.poses, seq.tracked, &scorer.scoring)
}

/// What [`score_or_reuse`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Rescored {
    /// One report per sequence, every one of the scorer's scoring.
    pub reports: Vec<FeasibilityReport>,
    /// How many were already of that scoring and kept as they were.
    pub reused: usize,
}

/// The reports of `seqs` under `scorer`'s scoring: a stored report of exactly that scoring (the
/// same model set, sigma_w and norm) is kept as it was (the w the bench showed and stored);
/// every other sequence is scored again in one batched pass. A stored report of another length
/// than its sequence is an error.
pub fn score_or_reuse(
    scorer: &Scorer,
    seqs: &[(PoseSequence<'_>, Option<&FeasibilityReport>)],
) -> LearningResult<Rescored> {
    let target = scorer.scoring();
    fn kept<'r>(stored: Option<&'r FeasibilityReport>, target: &Scoring) -> Option<&'r FeasibilityReport> {
        stored.filter(|r| target.is_recorded() && r.scoring == *target)
    }
    let keep = |stored| kept(stored, target);
    for (i, (seq, stored)) in seqs.iter().enumerate() {
        if let Some(r) = keep(*stored)
            && r.pose_w.len() != seq.poses.len()
        {
            return Err(crate::error::LearningError::Dimension {
                what: format!("stored feasibility of sequence {i}"),
                expected: seq.poses.len(),
                got: r.pose_w.len(),
            });
        }
    }
    let fresh: Vec<PoseSequence<'_>> = seqs
        .iter()
        .filter(|(_, stored)| keep(*stored).is_none())
        .map(|(s, _)| *s)
        .collect();
    let mut scored = score_demonstrations(scorer, &fresh)?.into_iter();
    let mut reports = Vec::with_capacity(seqs.len());
    let mut reused = 0;
    for (_, stored) in seqs {
        match keep(*stored) {
            Some(r) => {
                reused += 1;
                reports.push(r.clone());
            }
            None => reports.push(scored.next().ok_or_else(|| {
                crate::error::LearningError::NotEnoughData("the scorer returned too few reports".into())
            })?),
        }
    }
    Ok(Rescored { reports, reused })
}

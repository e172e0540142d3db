//! How a participant changes after a demonstration: towards their best traits where the
//! feedback view showed low feasibility, back towards their habits without it.

use super::config::Traits;
use super::motion::{HandMotion, MotionPhase};
use super::participant::Participant;

impl Participant {
    /// Learn from the feasibility shown after a demonstration: `step_times_secs[k]` is the
    /// time of step k, `w[k]` its feasibility and `residual[k]` the per-axis residual
    /// (translation 0..3, rotation 3..6) the view shows.
    pub fn see_feedback(
        &mut self,
        motion: &HandMotion,
        step_times_secs: &[f64],
        w: &[f64],
        residual: &[[f64; 6]],
    ) {
        let mut sum = [0.0_f64; 6];
        let mut count = [0usize; 6];
        let mut rot_share = [0.0_f64; 6];
        let index = |p: MotionPhase| match p {
            MotionPhase::Rest => 0,
            MotionPhase::Snap => 1,
            MotionPhase::Transport => 2,
            MotionPhase::Approach => 3,
            MotionPhase::Insertion => 4,
            MotionPhase::Hold => 5,
        };
        for (k, (&t, &wk)) in step_times_secs.iter().zip(w).enumerate() {
            if !wk.is_finite() {
                continue;
            }
            let i = index(motion.phase_at(t));
            sum[i] += 1.0 - wk;
            count[i] += 1;
            if let Some(r) = residual.get(k) {
                let lin: f64 = r[..3].iter().sum();
                let rot: f64 = r[3..].iter().sum();
                if lin + rot > 0.0 {
                    rot_share[i] += (1.0 - wk) * rot / (lin + rot);
                }
            }
        }
        let a = self.config.adaptation;
        let infeasibility = |i: usize| {
            if count[i] > 0 {
                sum[i] / count[i] as f64
            } else {
                0.0
            }
        };
        let rate = |u: f64| a.learning_rate * (u / a.infeasibility_scale).min(1.0);
        let share = |i: usize| if sum[i] > 0.0 { rot_share[i] / sum[i] } else { 0.5 };
        let overall =
            (0..6).map(|i| sum[i]).sum::<f64>() / (0..6).map(|i| count[i]).sum::<usize>().max(1) as f64;
        let cur = self.current.fields();
        let best = self.config.best.fields();
        // Per trait: how much of the learning rate applies.
        let transport = infeasibility(2);
        let rot = share(2);
        let near_vial = infeasibility(3).max(infeasibility(4));
        let step = [
            rate(transport) * (1.0 - 0.5 * rot),
            rate(overall) * 0.5,
            rate(overall) * 0.5,
            rate(near_vial),
            rate(near_vial),
            rate(transport) * rot,
            rate(infeasibility(1).max(infeasibility(0))),
        ];
        let next: [f64; 7] =
            std::array::from_fn(|k| best[k] + (cur[k] - best[k]) * (1.0 - step[k].clamp(0.0, 1.0)));
        self.current = Traits::from_fields(next);
    }

    /// A demonstration without feedback: drift back towards the habits.
    pub fn no_feedback(&mut self) {
        let r = self.config.adaptation.habit_return_per_demo;
        let cur = self.current.fields();
        let habits = self.config.habits.fields();
        self.current = Traits::from_fields(std::array::from_fn(|k| cur[k] + (habits[k] - cur[k]) * r));
    }
}

//! The report's tables as Markdown, and the texts of their cells (the app's Results screen
//! shows the same texts).

use std::fmt::Write as _;

use super::{FeasibilityRow, StudyTables, SuccessCell, TransitionPoint};
use crate::condition::Condition;
use crate::policy::Method;
use crate::stats::WelchTest;

/// "83.3 % (25/30) [66.4, 92.7]".
pub fn success_text(c: &SuccessCell) -> String {
    let s = &c.success;
    format!(
        "{:.1} % ({}/{}) [{:.1}, {:.1}]",
        100.0 * s.rate,
        s.successes,
        s.trials,
        100.0 * s.low,
        100.0 * s.high
    )
}

/// "timeout 3, touched_wall 2" (empty when every trial succeeded).
pub fn failures_text(c: &SuccessCell) -> String {
    c.failures
        .iter()
        .map(|(l, n)| format!("{l} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// "0.512 ± 0.081 (n 6)"; one value has no SD ("0.213 (n 1)") and none shows "–", so a table
/// never reads NaN.
pub fn mean_sd_text((mean, sd): (f64, f64), n: usize, digits: usize) -> String {
    match n {
        0 => "–".into(),
        1 => format!("{mean:.digits$} (n 1)"),
        _ => format!("{mean:.digits$} ± {sd:.digits$} (n {n})"),
    }
}

fn p_text(w: &WelchTest) -> String {
    if w.p_two_sided < 1e-4 {
        format!("{:.1e}", w.p_two_sided)
    } else {
        format!("{:.4}", w.p_two_sided)
    }
}

/// The participants of Table I, in the order of their first cell.
fn participants(cells: &[SuccessCell]) -> Vec<&str> {
    let mut out: Vec<&str> = Vec::new();
    for c in cells {
        if !out.contains(&c.participant.as_str()) {
            out.push(&c.participant);
        }
    }
    out
}

fn feasibility_table(title: &str, rows: &[FeasibilityRow]) -> String {
    let mut s = format!(
        "## {title}\n\n| participant | with feedback | without feedback | Welch t | df | p (two-sided) |\n|---|---|---|---|---|---|\n"
    );
    for r in rows {
        let side = |c: Condition| mean_sd_text(r.side(c), r.values(c).len(), 3);
        let (t, df, p) = r
            .welch
            .as_ref()
            .map_or(("–".into(), "–".into(), "–".into()), |w| {
                (format!("{:.2}", w.t), format!("{:.1}", w.df), p_text(w))
            });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {t} | {df} | {p} |",
            r.participant,
            side(Condition::WithFeedback),
            side(Condition::WithoutFeedback)
        );
    }
    s
}

impl StudyTables {
    /// Table I: a row per participant, a column per method; each cell the success rate with
    /// its 95 % Wilson interval, then the failure reasons.
    pub fn table1_markdown(&self) -> String {
        let mut s = format!(
            "## Table I: success rate per participant and method ({}; 95 % Wilson intervals; failures)\n\n| participant | {} |\n|---|{}\n",
            self.table1_source.as_deref().unwrap_or("no trials yet"),
            Method::ALL.map(Method::label).join(" | "),
            "---|".repeat(Method::ALL.len())
        );
        for p in participants(&self.table1) {
            s.push_str(&format!("| {p} |"));
            for m in Method::ALL {
                match self.table1.iter().find(|c| c.participant == p && c.method == m) {
                    Some(c) => {
                        let f = failures_text(c);
                        let sep = if f.is_empty() { "" } else { "; " };
                        s.push_str(&format!(" {}{sep}{f} |", success_text(c)));
                    }
                    None => s.push_str(" - |"),
                }
            }
            s.push('\n');
        }
        s
    }

    /// Which models scored w, then the feasibility with vs without feedback (and any table
    /// beside it).
    pub fn feasibility_markdown(&self) -> String {
        let mut s = String::new();
        if !self.scoring_lines.is_empty() {
            s.push_str("## Which models scored w\n\n");
            for l in &self.scoring_lines {
                s.push_str(l);
                s.push_str(if l.starts_with("- ") { "\n" } else { "\n\n" });
            }
        }
        s.push_str(&feasibility_table(
            &format!(
                "Feasibility with vs without feedback (per-demonstration mean w, {})",
                self.feasibility_source
            ),
            &self.feasibility,
        ));
        for extra in &self.extra_feasibility {
            s.push('\n');
            s.push_str(&feasibility_table(&extra.title, &extra.rows));
        }
        s
    }

    /// The transition: per demonstration index, mean ± SD of w across participants.
    pub fn transition_markdown(&self) -> String {
        transition_markdown(&self.transition())
    }
}

fn transition_markdown(points: &[TransitionPoint]) -> String {
    let mut s = String::from(
        "## Feasibility transition over the demonstrations (mean w ± SD across participants)\n\n| # | with feedback | without feedback |\n|---|---|---|\n",
    );
    for p in points {
        let side = |c: Condition| {
            let (m, sd, n) = p.side(c);
            mean_sd_text((m, sd), n, 3)
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            p.index,
            side(Condition::WithFeedback),
            side(Condition::WithoutFeedback)
        );
    }
    s
}

//! Seeds added to a design after it was fixed: a named extension, recorded beside the design in
//! `extension-NAME.toml` (the seeds it adds, the design it extends by SHA-256, why, and when),
//! never a rewrite of `design.toml`. The report reads the design's own seeds first and then,
//! separately, the design with its extensions, and says which is which.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::design::WeightingDesign;
use crate::digest::sha256_hex;
use crate::error::{LearningError, LearningResult};

/// One extension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Extension {
    /// Its name (`[a-z0-9_-]+`), the file's too.
    pub name: String,
    /// SHA-256 of the `design.toml` it extends.
    pub design_sha256: String,
    /// The seeds it adds (none of the design's or another extension's).
    pub seeds: Vec<u64>,
    /// Why, in words.
    pub reason: String,
    /// When it was recorded (UTC, RFC 3339).
    pub recorded_utc: String,
}

fn invalid(reason: String) -> LearningError {
    LearningError::InvalidSetting {
        field: "extension".into(),
        reason,
    }
}

/// The file of extension `name` in `dir`.
pub fn extension_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("extension-{name}.toml"))
}

/// SHA-256 of the design as written in `dir`.
pub fn design_digest(dir: &Path) -> LearningResult<String> {
    let path = dir.join(super::DESIGN_FILE);
    let text = std::fs::read(&path).map_err(crate::error::io_err(&path))?;
    Ok(sha256_hex(&text))
}

impl Extension {
    /// Check the name.
    pub fn check_name(name: &str) -> LearningResult<()> {
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
        {
            return Err(invalid(format!(
                "`{name}` is not an extension name (lower-case letters, digits, - and _)"
            )));
        }
        Ok(())
    }

    /// Every extension recorded in `dir`, by name; one that does not parse, or extends another
    /// design, is an error naming its file.
    pub fn read_all(dir: &Path) -> LearningResult<Vec<Self>> {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return Ok(Vec::new());
        };
        let digest = match design_digest(dir) {
            Ok(d) => d,
            Err(_) => return Ok(Vec::new()),
        };
        let mut paths: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("extension-") && n.ends_with(".toml"))
            })
            .collect();
        paths.sort();
        paths
            .iter()
            .map(|p| {
                let text = std::fs::read_to_string(p).map_err(crate::error::io_err(p))?;
                let e: Self = toml::from_str(&text).map_err(|e| LearningError::Malformed {
                    path: p.display().to_string(),
                    record: 0,
                    reason: format!("not an extension of a weighting design: {e}"),
                })?;
                if e.design_sha256 != digest {
                    return Err(invalid(format!(
                        "{} extends another design than {} holds",
                        p.display(),
                        super::DESIGN_FILE
                    )));
                }
                Ok(e)
            })
            .collect()
    }

    /// Record extension `name` of the design in `dir` up to `total_seeds` seeds (the design's,
    /// then earlier extensions', then the new ones, numbered on). Recording the same extension
    /// again is a no-op; the same name with other seeds, or no seed to add, is refused.
    pub fn record(
        dir: &Path,
        design: &WeightingDesign,
        name: &str,
        total_seeds: usize,
        reason: &str,
    ) -> LearningResult<Self> {
        Self::check_name(name)?;
        let existing = Self::read_all(dir)?;
        let before = extended(design, &existing);
        let mut seeds = Vec::new();
        let mut next = before.seeds.iter().copied().max().map_or(0, |m| m + 1);
        if let Some(e) = existing.iter().find(|e| e.name == name) {
            if before.seeds.len() == total_seeds {
                return Ok(e.clone());
            }
            return Err(invalid(format!(
                "extension `{name}` is already recorded with {} seeds; give the new one another name",
                e.seeds.len()
            )));
        }
        while before.seeds.len() + seeds.len() < total_seeds {
            seeds.push(next);
            next += 1;
        }
        if seeds.is_empty() {
            return Err(invalid(format!(
                "the design and its extensions have {} seeds already: an extension adds seeds (--seeds above that)",
                before.seeds.len()
            )));
        }
        let e = Self {
            name: name.to_owned(),
            design_sha256: design_digest(dir)?,
            seeds,
            reason: reason.to_owned(),
            recorded_utc: now_utc(),
        };
        e.save(dir)?;
        Ok(e)
    }

    /// Write it into `dir` as `extension-NAME.toml` (recording it, or copying it in a merge).
    pub fn save(&self, dir: &Path) -> LearningResult<()> {
        let text = toml::to_string(self).map_err(|x| invalid(format!("cannot write it: {x}")))?;
        crate::error::write_atomically(
            &extension_path(dir, &self.name),
            format!("# Seeds added to design.toml after it was fixed.\n{text}").as_bytes(),
        )
    }
}

/// Now, UTC, as `YYYY-MM-DDTHH:MM:SSZ` (the civil date from the days since 1970).
fn now_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Howard Hinnant's days-to-civil.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// The design with the seeds of `extensions` appended (the power calculation recomputed for
/// them; the preset names the extensions).
pub fn extended(design: &WeightingDesign, extensions: &[Extension]) -> WeightingDesign {
    let mut d = design.clone();
    for e in extensions {
        d.seeds.extend(&e.seeds);
        d.preset = format!("{} + {}", d.preset, e.name);
    }
    d.refresh_power();
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::weighting::presets::DesignBase;
    use fabco_hw::sim::ParticipantConfig;

    #[test]
    fn an_extension_is_recorded_beside_the_design_and_adds_seeds_only() {
        let dir = tempfile::tempdir().expect("tmp");
        let p = ParticipantConfig::shipped();
        let d = WeightingDesign::preset(
            "smoke",
            DesignBase {
                participants: &p,
                bench_sha256: "b",
                window_steps: 2,
            },
        )
        .expect("smoke");
        d.fix_in(dir.path()).expect("design");
        let e = Extension::record(dir.path(), &d, "more", 4, "narrower intervals").expect("record");
        assert_eq!(e.seeds, vec![2, 3]);
        assert!(extension_path(dir.path(), "more").exists());
        assert_eq!(
            Extension::record(dir.path(), &d, "more", 4, "again").expect("same"),
            e
        );
        let again = Extension::record(dir.path(), &d, "more", 6, "x")
            .unwrap_err()
            .to_string();
        assert!(again.contains("already recorded"), "{again}");
        let none = Extension::record(dir.path(), &d, "none", 3, "x")
            .unwrap_err()
            .to_string();
        assert!(none.contains("adds seeds"), "{none}");
        let all = Extension::read_all(dir.path()).expect("read");
        let x = extended(&d, &all);
        assert_eq!(x.seeds, vec![0, 1, 2, 3]);
        assert_eq!(
            WeightingDesign::read(dir.path()).expect("read"),
            Some(d.clone()),
            "design.toml unchanged"
        );
        assert!(Extension::check_name("Bad Name").is_err());
    }
}

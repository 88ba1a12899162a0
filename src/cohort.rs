//! A cohort: many simulated patients that differ, each with its own namespace, seed and model
//! parameters, planned before anything runs. The plan is pure (no ROS, no I/O beyond reading
//! the files it is given): the ward ([`crate::ros::ward`]) runs it, the tests read it.
//!
//! Patient `i` of a cohort seeded `s` has model seed [`distribution::patient_seed`]`(s, i)`
//! and draws each distributed parameter from its own stream
//! ([`distribution::draw_rng`]`(s, i, name)`), so a patient is the same whatever the cohort's
//! size, whatever index range a process hosts, and whichever other parameters the file draws.
//! Its configuration is the base configuration (file, preset, `--set`) with the cohort's values
//! as one more layer, validated by the same rules, so a bad draw is refused naming the
//! patient, the parameter and the range, and nothing starts.
//!
//! | module | owns |
//! |---|---|
//! | [`distribution`] | fixed, uniform, normal, log-normal values truncated to a range; the seeds |
//! | [`file`] | the cohort file (`config/ward.yaml`) and its checks |

pub mod distribution;
pub mod file;

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::PathBuf;

use serde_yaml::Value;

use crate::config::{Config, ConfigError, Origin, Override};

use distribution::{draw_rng, patient_seed};
pub use file::{CohortFile, CohortFileError, Spread, DEFAULT_PREFIX};

/// The most patients one process hosts. Each patient is a ROS node with about 30 DDS endpoints
/// on the one participant; this bound keeps a ward within what one process's participant and
/// pool were built for (docs/WARD.md, Limits, says how far it has been measured).
pub const MAX_PATIENTS_PER_PROCESS: u32 = 500;

/// The highest patient index (namespaces have at least three digits; indices stay below this).
pub const MAX_INDEX: u32 = 1_000_000;

/// Which patients of a cohort this process hosts: `0..n` for a whole cohort of `n`, or a part
/// of one (`50..100`) when a cohort is split over processes or hosts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PatientRange(pub Range<u32>);

/// Why a cohort cannot be planned. Nothing has started when this is returned.
#[derive(Debug, thiserror::Error)]
pub enum CohortError {
    /// `--patients` is not `N` or `A..B`.
    #[error("--patients `{text}`: expected a count N (patients 0..N) or an index range A..B")]
    BadRange {
        /// What was given.
        text: String,
    },
    /// The range holds no patient.
    #[error("--patients {start}..{end}: no patients (a cohort needs at least one)")]
    Empty {
        /// Start of the range.
        start: u32,
        /// End of the range.
        end: u32,
    },
    /// More patients than one process can serve.
    #[error(
        "--patients {start}..{end}: {count} patients in one process, more than the {max} one \
         process can serve (each is a ROS node with ~30 DDS endpoints on one participant; past \
         that, discovery does not settle). Split the cohort over processes: --patients 0..{max} \
         in one, --patients {max}..{end} in the next"
    )]
    TooMany {
        /// Start of the range.
        start: u32,
        /// End of the range.
        end: u32,
        /// Patients asked for.
        count: u32,
        /// The limit.
        max: u32,
    },
    /// An index is beyond [`MAX_INDEX`].
    #[error("--patients {start}..{end}: indices must stay below {MAX_INDEX}")]
    IndexTooHigh {
        /// Start of the range.
        start: u32,
        /// End of the range.
        end: u32,
    },
    /// The namespace prefix does not make valid ROS namespaces.
    #[error("namespace prefix `{prefix}`: {reason}")]
    BadPrefix {
        /// The prefix.
        prefix: String,
        /// Why.
        reason: String,
    },
    /// The cohort file.
    #[error(transparent)]
    File(#[from] CohortFileError),
    /// A patient's configuration (a drawn or overridden value against the model's rules).
    #[error("patient {index}")]
    Patient {
        /// The patient.
        index: u32,
        /// What the configuration said.
        #[source]
        source: ConfigError,
    },
    /// A draw fell outside its range ten thousand times in a row (a checked distribution does
    /// not do this; report it).
    #[error("patient {index}: no value of {parameter} inside its range could be drawn")]
    Draw {
        /// The patient.
        index: u32,
        /// The parameter.
        parameter: String,
    },
}

impl PatientRange {
    /// Parses `N` (patients `0..N`) or `A..B` and checks it against the per-process limit.
    pub fn parse(text: &str) -> Result<PatientRange, CohortError> {
        let bad = || CohortError::BadRange { text: text.into() };
        let (start, end) = match text.split_once("..") {
            Some((a, b)) => (
                a.trim().parse::<u32>().map_err(|_| bad())?,
                b.trim().parse::<u32>().map_err(|_| bad())?,
            ),
            None => (0, text.trim().parse::<u32>().map_err(|_| bad())?),
        };
        PatientRange::new(start, end)
    }

    /// `start..end`, checked.
    pub fn new(start: u32, end: u32) -> Result<PatientRange, CohortError> {
        if end <= start {
            return Err(CohortError::Empty { start, end });
        }
        if end > MAX_INDEX {
            return Err(CohortError::IndexTooHigh { start, end });
        }
        let count = end - start;
        if count > MAX_PATIENTS_PER_PROCESS {
            return Err(CohortError::TooMany {
                start,
                end,
                count,
                max: MAX_PATIENTS_PER_PROCESS,
            });
        }
        Ok(PatientRange(start..end))
    }

    /// How many patients.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Always false: a range holds at least one patient.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// How to build the cohort.
#[derive(Debug, Clone)]
pub struct CohortInputs {
    /// The base configuration file (`None`: the built-in default).
    pub config: Option<PathBuf>,
    /// The base preset.
    pub preset: Option<String>,
    /// Overrides over the base file (`--set`, flags), the same for every patient.
    pub overrides: Vec<Override>,
    /// The cohort file, if any (without one every patient has the base parameters and only
    /// its seed differs).
    pub file: Option<CohortFile>,
    /// The cohort seed when there is no file (the file's `seed` otherwise, unless given here).
    pub seed: Option<u64>,
    /// The namespace prefix, over the file's.
    pub prefix: Option<String>,
}

/// One value a patient got from the cohort file.
#[derive(Debug, Clone, PartialEq)]
pub struct PatientValue {
    /// The parameter's config name.
    pub name: String,
    /// The value.
    pub value: Value,
    /// Where it came from: the distribution it was drawn from, `fixed`, or `override`.
    pub source: String,
}

/// One patient, planned.
#[derive(Debug, Clone)]
pub struct PatientPlan {
    /// Its index in the cohort.
    pub index: u32,
    /// Its ROS namespace (`/patient_007`).
    pub namespace: String,
    /// Its full configuration (model seed, parameters, `node:` with the namespace).
    pub config: Config,
    /// What the cohort file gave it, in name order.
    pub values: Vec<PatientValue>,
}

/// A whole plan.
#[derive(Debug, Clone)]
pub struct CohortPlan {
    /// The cohort seed.
    pub seed: u64,
    /// The namespace prefix.
    pub prefix: String,
    /// The patients this process hosts, by index.
    pub patients: Vec<PatientPlan>,
}

/// The namespace of patient `index`: `/<prefix><index>` with at least three digits.
pub fn namespace(prefix: &str, index: u32) -> String {
    format!("/{prefix}{index:03}")
}

/// Checks a namespace prefix (what `--prefix` and a cohort file's `namespace_prefix` give).
pub fn check_prefix(prefix: &str) -> Result<(), CohortError> {
    let ok = !prefix.is_empty()
        && prefix.starts_with(|c: char| c.is_ascii_alphabetic())
        && prefix
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/')
        && !prefix.contains("//")
        && !prefix.ends_with('/');
    if ok {
        Ok(())
    } else {
        Err(CohortError::BadPrefix {
            prefix: prefix.into(),
            reason: "a ROS namespace part starts with a letter and holds only letters, digits, \
                     `_` and single `/` between parts"
                .into(),
        })
    }
}

/// The values the cohort file gives patient `index`: each spread drawn or fixed, then the
/// patient's overrides over them.
fn patient_values(
    file: &CohortFile,
    seed: u64,
    index: u32,
) -> Result<Vec<PatientValue>, CohortError> {
    let mut values: BTreeMap<String, PatientValue> = BTreeMap::new();
    for (name, spread) in &file.parameters {
        let (value, source) = match spread {
            Spread::Value(value) => (value.clone(), "fixed".to_string()),
            Spread::Numeric(distribution) => {
                let range = file::numeric_range(name).expect("checked when the file was read");
                let drawn = distribution
                    .draw(&mut draw_rng(seed, index, name), range)
                    .ok_or_else(|| CohortError::Draw {
                        index,
                        parameter: name.clone(),
                    })?;
                (Value::from(drawn), distribution.to_string())
            }
        };
        values.insert(
            name.clone(),
            PatientValue {
                name: name.clone(),
                value,
                source,
            },
        );
    }
    for (name, value) in file.overrides.get(&index).into_iter().flatten() {
        values.insert(
            name.clone(),
            PatientValue {
                name: name.clone(),
                value: value.clone(),
                source: "override".into(),
            },
        );
    }
    Ok(values.into_values().collect())
}

/// Plans the patients of `range`.
pub fn plan(inputs: &CohortInputs, range: &PatientRange) -> Result<CohortPlan, CohortError> {
    let seed = inputs
        .seed
        .or(inputs.file.as_ref().map(|f| f.seed))
        .unwrap_or(1);
    let prefix = inputs
        .prefix
        .clone()
        .or(inputs.file.as_ref().map(|f| f.namespace_prefix.clone()))
        .unwrap_or_else(|| DEFAULT_PREFIX.into());
    check_prefix(&prefix)?;
    let mut patients = Vec::with_capacity(range.len());
    for index in range.0.clone() {
        let namespace = namespace(&prefix, index);
        let values = match &inputs.file {
            Some(file) => patient_values(file, seed, index)?,
            None => Vec::new(),
        };
        let file_name = inputs
            .file
            .as_ref()
            .map(|f| f.path.display().to_string())
            .unwrap_or_else(|| "the cohort".into());
        let mut overrides = inputs.overrides.clone();
        for v in &values {
            overrides.push(Override {
                origin: Origin::Cohort(format!(
                    "{file_name}: patient {index}: {} ({})",
                    v.name, v.source
                )),
                key: format!("model.{}", v.name),
                value: v.value.clone(),
            });
        }
        let cohort = |what: &str| Origin::Cohort(format!("cohort patient {index}: {what}"));
        overrides.push(Override {
            origin: cohort("seed"),
            key: "seed".into(),
            value: Value::from(patient_seed(seed, index)),
        });
        overrides.push(Override {
            origin: cohort("namespace"),
            key: "node.namespace".into(),
            value: Value::from(namespace.as_str()),
        });
        let config = Config::load_with_origins(
            inputs.config.as_deref(),
            inputs.preset.as_deref(),
            &overrides,
        )
        .map_err(|source| CohortError::Patient { index, source })?;
        patients.push(PatientPlan {
            index,
            namespace,
            config,
            values,
        });
    }
    Ok(CohortPlan {
        seed,
        prefix,
        patients,
    })
}

/// What a recording of the cohort carries besides the first patient's run metadata: the
/// cohort seed and prefix, the cohort file's text, and every patient's namespace, seed and
/// values (`cohort.patient.<index>`, one YAML line each), so the run can be reproduced.
pub fn metadata(plan: &CohortPlan, file: Option<&CohortFile>) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    out.insert("cohort.seed".into(), plan.seed.to_string());
    out.insert("cohort.prefix".into(), plan.prefix.clone());
    out.insert("cohort.patients".into(), plan.patients.len().to_string());
    if let Some(file) = file {
        out.insert("cohort.file".into(), file.path.display().to_string());
        out.insert("cohort.file_text".into(), file.text.clone());
    }
    for patient in &plan.patients {
        out.insert(
            format!("cohort.patient.{}", patient.index),
            patient.summary(),
        );
    }
    out
}

impl PatientPlan {
    /// `namespace: /patient_007, seed: N, theta_cna_s: 1.73, ...` on one line.
    pub fn summary(&self) -> String {
        let mut parts = vec![
            format!("namespace: {}", self.namespace),
            format!("seed: {}", self.config.seed),
        ];
        for v in &self.values {
            let text = serde_yaml::to_string(&v.value).unwrap_or_default();
            parts.push(format!("{}: {}", v.name, text.trim()));
        }
        format!("{{{}}}", parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const WARD: &str = include_str!("../config/ward.yaml");

    /// The error and its causes, as `main` prints them (`{:#}`).
    fn chain(e: &(dyn std::error::Error + 'static)) -> String {
        let mut text = e.to_string();
        let mut cause = e.source();
        while let Some(c) = cause {
            text = format!("{text}: {c}");
            cause = c.source();
        }
        text
    }

    fn inputs(text: &str) -> CohortInputs {
        CohortInputs {
            config: None,
            preset: None,
            overrides: Vec::new(),
            file: Some(CohortFile::parse(Path::new("ward.yaml"), text).unwrap()),
            seed: None,
            prefix: None,
        }
    }

    #[test]
    fn patient_7_of_ten_is_patient_7_of_a_hundred_and_of_the_range_5_to_9() {
        let inputs = inputs(WARD);
        let of = |start, end| {
            plan(&inputs, &PatientRange::new(start, end).unwrap())
                .unwrap()
                .patients
                .into_iter()
                .find(|p| p.index == 7)
                .unwrap()
        };
        let (ten, hundred, part) = (of(0, 10), of(0, 100), of(5, 9));
        for other in [&hundred, &part] {
            assert_eq!(ten.config.seed, other.config.seed);
            assert_eq!(ten.config.model, other.config.model);
            assert_eq!(ten.values, other.values);
            assert_eq!(ten.namespace, "/patient_007");
        }
        // Patient 7's override is in force; drawn values differ between patients.
        assert_eq!(ten.config.model.xi_cna_s, 1.0);
        assert_ne!(of(0, 10).config.model.k_vna, {
            let p = plan(&inputs, &PatientRange::new(0, 10).unwrap()).unwrap();
            p.patients[6].config.model.k_vna
        });
    }

    #[test]
    fn the_default_ward_draws_inside_its_stated_spreads() {
        let plan = plan(&inputs(WARD), &PatientRange::new(0, 20).unwrap()).unwrap();
        assert_eq!(plan.patients.len(), 20);
        for p in &plan.patients {
            assert!(
                (1.8..=2.6).contains(&p.config.model.k_vna),
                "{}",
                p.summary()
            );
        }
        assert_eq!(plan.patients[3].config.model.theta_cna_s, 3.0);
        let seeds: std::collections::BTreeSet<u64> =
            plan.patients.iter().map(|p| p.config.seed).collect();
        assert_eq!(seeds.len(), 20, "every patient has its own seed");
    }

    #[test]
    fn bad_ranges_and_files_are_refused_naming_the_cause() {
        assert!(matches!(
            PatientRange::parse("0"),
            Err(CohortError::Empty { .. })
        ));
        assert!(matches!(
            PatientRange::parse("5..5"),
            Err(CohortError::Empty { .. })
        ));
        assert!(matches!(
            PatientRange::parse("ten"),
            Err(CohortError::BadRange { .. })
        ));
        assert!(matches!(
            PatientRange::parse("0..501"),
            Err(CohortError::TooMany { max: 500, .. })
        ));
        let e = CohortFile::parse(
            Path::new("w.yaml"),
            "parameters: {theta_cna_s: {uniform: [-1, 2]}}",
        )
        .unwrap_err();
        assert!(
            chain(&e).contains("w.yaml: theta_cna_s: uniform(-1, 2) lies outside"),
            "{e}"
        );
        let e = CohortFile::parse(Path::new("w.yaml"), "parameters: {theta_cna: 1.0}").unwrap_err();
        assert!(e.to_string().contains("unknown model parameter"), "{e}");
        let e = CohortFile::parse(Path::new("w.yaml"), "patients: [1").unwrap_err();
        assert!(matches!(e, CohortFileError::Yaml { .. }), "{e}");
        let e = CohortFile::parse(Path::new("w.yaml"), "pateints: 3").unwrap_err();
        assert!(e.to_string().contains("unknown key"), "{e}");
        // A per-patient value against the model's own rules: the patient and the key are named.
        let bad = inputs("overrides: {2: {xi_cna_s: 5.0}}");
        let e = plan(&bad, &PatientRange::new(0, 3).unwrap()).unwrap_err();
        let text = chain(&e);
        assert!(
            text.contains("patient 2") && text.contains("xi_cna_s"),
            "{text}"
        );
        let mut prefix = inputs(WARD);
        prefix.prefix = Some("9bad".into());
        assert!(matches!(
            plan(&prefix, &PatientRange::new(0, 1).unwrap()),
            Err(CohortError::BadPrefix { .. })
        ));
    }
}

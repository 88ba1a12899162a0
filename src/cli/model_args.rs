//! Options shared by every subcommand that builds a model: where the configuration comes from
//! and how it is overridden, plus the progress bar the batch commands show.

use std::path::PathBuf;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use serde_yaml::Value;
use sh_cardio::config::{labelled_sets, Config, Origin, Override};

use super::limits;

/// `--config`, `--preset`, `--set`.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelArgs {
    /// Configuration file (YAML); default: the built-in copy of config/default.yaml.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Parameter preset: printed (default), original-cvna, figure-fit.
    #[arg(long, value_name = "P")]
    pub preset: Option<String>,
    /// Override one value, e.g. --set model.k_vna=2.2 or --set theta_cna_s=3 (repeatable;
    /// applied in order, after the file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

impl ModelArgs {
    /// Loads the configuration with `extra` overrides applied after the user's `--set`s
    /// (the subcommand's own flags, such as `--theta-cna`).
    pub fn load(&self, extra: &[Override]) -> anyhow::Result<Config> {
        let mut overrides = labelled_sets(&self.sets)?;
        overrides.extend_from_slice(extra);
        Ok(Config::load_with_origins(
            self.config.as_deref(),
            self.preset.as_deref(),
            &overrides,
        )?)
    }
}

/// A progress bar on stderr (hidden when stderr is not a terminal), for runs longer than a
/// second: it appears only after that second has passed.
pub fn progress_bar(len: u64, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    let template = format!(
        "{{spinner}} [{{elapsed_precise}}] {{bar:40}} {{pos}}/{{len}} {unit} (eta {{eta}})"
    );
    if let Ok(style) = ProgressStyle::with_template(&template) {
        bar.set_style(style);
    }
    bar.enable_steady_tick(Duration::from_millis(250));
    bar
}

/// A spinner with a message on stderr (hidden when stderr is not a terminal), for work
/// measured in stages rather than units.
pub fn spinner() -> ProgressBar {
    let bar = ProgressBar::new_spinner();
    if let Ok(style) = ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}") {
        bar.set_style(style);
    }
    bar.enable_steady_tick(Duration::from_millis(250));
    bar
}

/// Respiration switch as the command line spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    /// Respiratory modulation |sin(π f_r t)| drives ν_s and ν_p.
    On,
    /// Replaced by its mean 2/π (the paper's analyses).
    Off,
}

/// The model flags of `simulate` and `sweep`: shorthands for the `--set`s they stand for,
/// applied after the file and the user's `--set`s.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelFlags {
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = limits::DELAY_S,
        help = limits::DELAY_S.help("Mean sympathetic delay to the heart θ_cNa, s (default: the config's, 1.65)."))]
    pub theta_cna: Option<f64>,
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = limits::DELAY_S,
        help = limits::DELAY_S.help("Mean sympathetic delay to the vessels θ_vNa, s (default: the config's, 1.65)."))]
    pub theta_vna: Option<f64>,
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = limits::DELAY_S,
        help = limits::DELAY_S.help("Noise half-width on θ_cNa, ξ̂_cNa, s (default 0; at most θ_cNa)."))]
    pub xi_cna: Option<f64>,
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = limits::DELAY_S,
        help = limits::DELAY_S.help("Noise half-width on θ_vNa, ξ̂_vNa, s (default 0; at most θ_vNa)."))]
    pub xi_vna: Option<f64>,
    /// When ξ is drawn: per-beat (default) or per-step.
    #[arg(long, value_name = "MODE")]
    pub noise_mode: Option<String>,
    #[arg(long, value_name = "N", value_parser = limits::SEED,
        help = limits::SEED.help("Delay-noise seed (default: the config's, 1)."))]
    pub seed: Option<u64>,
    /// Respiratory modulation (default: the config's, off as in the paper).
    #[arg(long, value_enum)]
    pub respiration: Option<OnOff>,
}

impl ModelFlags {
    /// The overrides these flags stand for, each labelled with its flag, so that a value the
    /// model refuses (`--xi-cna 2` above θ_cNa) is blamed on the flag the user typed.
    pub fn overrides(&self) -> anyhow::Result<Vec<Override>> {
        let mut overrides = Vec::new();
        let mut push = |flag: &'static str, key: &str, value: Option<Value>| {
            if let Some(value) = value {
                overrides.push(Override {
                    origin: Origin::Flag(flag),
                    key: key.into(),
                    value,
                });
            }
        };
        push(
            "theta-cna",
            "model.theta_cna_s",
            self.theta_cna.map(Value::from),
        );
        push(
            "theta-vna",
            "model.theta_vna_s",
            self.theta_vna.map(Value::from),
        );
        push("xi-cna", "model.xi_cna_s", self.xi_cna.map(Value::from));
        push("xi-vna", "model.xi_vna_s", self.xi_vna.map(Value::from));
        if let Some(mode) = &self.noise_mode {
            let mode: sh_cardio::model::NoiseMode = mode.parse()?;
            push(
                "noise-mode",
                "model.noise_mode",
                Some(Value::from(mode.to_string())),
            );
        }
        push(
            "respiration",
            "model.respiration",
            self.respiration.map(|r| Value::from(r == OnOff::On)),
        );
        push("seed", "seed", self.seed.map(Value::from));
        Ok(overrides)
    }
}

/// How long each run lasts and how much of its start is discarded (the paper: 1000 s, 500 s).
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct RunLength {
    #[arg(long, value_name = "S", default_value_t = 1000.0, value_parser = limits::RUN_DURATION_S,
        help = limits::RUN_DURATION_S.help("Simulated time of each run, s, transient included (a sweep also has a total: docs/LIMITS.md)."))]
    pub duration_s: f64,
    #[arg(long, value_name = "S", default_value_t = 500.0, value_parser = limits::TRANSIENT_S,
        help = limits::TRANSIENT_S.help("Discarded start of each run, s (the paper discards 500 s); below --duration-s."))]
    pub transient_s: f64,
}

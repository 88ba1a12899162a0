//! The ECG options of `sh_cardio simulate`: `--ecg FILE`, `--wfdb DIR/NAME` and the
//! synthesiser's settings (docs/ECG.md).

use std::path::PathBuf;

use sh_cardio::batch::ecg::EcgSpec;
use sh_cardio::ecg::EcgConfig;

/// ECG outputs of a run.
#[derive(Debug, clap::Args)]
pub struct EcgArgs {
    /// Write the synthetic ECG, locked to the model's beats, as CSV: t_s,ecg_mv,r_peak_beat (the
    /// model beat index on the sample nearest each R peak). After the transient; it ends 0.5 s
    /// before the run (the stream's latency).
    #[arg(long, value_name = "FILE")]
    ecg: Option<PathBuf>,
    /// Write a PhysioNet WFDB record DIR/NAME (.hea, .dat in format 16, .atr): the ECG,
    /// arterial pressure at --wfdb-abp-rate-hz, and an N annotation at every model beat.
    /// An existing record is never overwritten.
    #[arg(long, value_name = "DIR/NAME")]
    wfdb: Option<PathBuf>,
    /// ECG sample rate, Hz (125 ..= 1000).
    #[arg(long, value_name = "R", default_value_t = EcgConfig::default().sample_rate_hz)]
    ecg_rate_hz: f64,
    /// White measurement noise, standard deviation, mV (0 ..= 5).
    #[arg(long, value_name = "MV", default_value_t = 0.0)]
    ecg_noise_mv: f64,
    /// Random baseline wander, RMS, mV (0 ..= 5).
    #[arg(long, value_name = "MV", default_value_t = 0.0)]
    ecg_wander_mv: f64,
    /// Mains interference amplitude, mV (0 ..= 5).
    #[arg(long, value_name = "MV", default_value_t = 0.0)]
    ecg_mains_mv: f64,
    /// Mains frequency, Hz (50 or 60).
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    ecg_mains_hz: f64,
    /// Seed of the ECG noise (default: the run's seed; the ECG has its own stream either way).
    #[arg(long, value_name = "N")]
    ecg_seed: Option<u64>,
    /// Arterial pressure's rate in the WFDB record, Hz (the ECG rate must be a whole multiple).
    #[arg(long, value_name = "R", default_value_t = 125.0)]
    wfdb_abp_rate_hz: f64,
}

impl EcgArgs {
    /// What to write, if anything was asked for.
    pub fn spec(&self, run_seed: u64, comments: Vec<String>) -> Option<EcgSpec> {
        if self.ecg.is_none() && self.wfdb.is_none() {
            return None;
        }
        Some(EcgSpec {
            config: EcgConfig {
                sample_rate_hz: self.ecg_rate_hz,
                noise_mv: self.ecg_noise_mv,
                wander_mv: self.ecg_wander_mv,
                mains_mv: self.ecg_mains_mv,
                mains_hz: self.ecg_mains_hz,
                ..EcgConfig::default()
            },
            seed: self.ecg_seed.unwrap_or(run_seed),
            csv: self.ecg.clone(),
            wfdb: self.wfdb.clone(),
            abp_rate_hz: self.wfdb_abp_rate_hz,
            comments,
        })
    }
}

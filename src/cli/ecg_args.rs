//! The ECG options of `sh_cardio simulate`: `--ecg FILE`, `--wfdb DIR/NAME`, `--edf FILE` and
//! the synthesiser's settings (docs/ECG.md).

use std::path::PathBuf;

use sh_cardio::batch::ecg::EcgSpec;
use sh_cardio::ecg::EcgConfig;
use sh_cardio::edf::writer::EdfIdentity;

use super::limits;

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
    /// Write an EDF+ file (e.g. run.edf): the same ECG and arterial pressure as --wfdb, in
    /// 1-s data records, and an N annotation at every model beat. Never over an existing file.
    #[arg(long, value_name = "FILE")]
    edf: Option<PathBuf>,
    #[arg(long, value_name = "R", default_value_t = EcgConfig::default().sample_rate_hz,
        value_parser = limits::ECG_RATE_HZ, help = limits::ECG_RATE_HZ.help("ECG sample rate, Hz."))]
    ecg_rate_hz: f64,
    #[arg(long, value_name = "MV", default_value_t = 0.0, value_parser = limits::ECG_MV,
        help = limits::ECG_MV.help("White measurement noise, standard deviation, mV."))]
    ecg_noise_mv: f64,
    #[arg(long, value_name = "MV", default_value_t = 0.0, value_parser = limits::ECG_MV,
        help = limits::ECG_MV.help("Random baseline wander, RMS, mV."))]
    ecg_wander_mv: f64,
    #[arg(long, value_name = "MV", default_value_t = 0.0, value_parser = limits::ECG_MV,
        help = limits::ECG_MV.help("Mains interference amplitude, mV."))]
    ecg_mains_mv: f64,
    #[arg(long, value_name = "HZ", default_value_t = 50.0, value_parser = limits::MAINS_HZ,
        help = limits::MAINS_HZ.help("Mains frequency, Hz: 50 or 60."))]
    ecg_mains_hz: f64,
    #[arg(long, value_name = "N", value_parser = limits::SEED,
        help = limits::SEED.help("Seed of the ECG noise (default: the run's seed; the ECG has its own stream either way)."))]
    ecg_seed: Option<u64>,
    #[arg(long, value_name = "R", default_value_t = 125.0, value_parser = limits::WFDB_ABP_RATE_HZ,
        help = limits::WFDB_ABP_RATE_HZ.help("Arterial pressure's rate in the WFDB record and the EDF+ file, Hz (the ECG rate must be a whole multiple)."))]
    wfdb_abp_rate_hz: f64,
}

impl EcgArgs {
    /// What to write, if anything was asked for.
    pub fn spec(&self, run_seed: u64, comments: Vec<String>) -> Option<EcgSpec> {
        if self.ecg.is_none() && self.wfdb.is_none() && self.edf.is_none() {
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
            edf: self.edf.clone(),
            abp_rate_hz: self.wfdb_abp_rate_hz,
            comments,
            edf_identity: EdfIdentity {
                patient: format!("simulated_seed_{run_seed}"),
                equipment: format!("sh_cardio_{}", env!("CARGO_PKG_VERSION")),
                transducers: vec![
                    "synthetic ECG (sh_cardio, ECGSYN waves on the model's beats)".to_string(),
                    "Seidel-Herzel model arterial pressure".to_string(),
                ],
            },
        })
    }
}

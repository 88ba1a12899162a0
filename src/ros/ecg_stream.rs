//! The live ECG of one patient: an [`EcgSynthesiser`] fed the model's beats as the driver steps
//! it, cut into blocks of `block_s` of simulated time ([`EcgSettings::block_s`]); a tick
//! publishes the whole blocks that became final, as one message (none when none did). Pure
//! like the driver that owns it: no DDS, no clock; the driver passes the model's time in and
//! publishes the [`EcgBlock`]s it gets back.
//!
//! The synthesiser is the batch run's (`sh_cardio simulate --ecg`), fed the same beats and
//! asked for the same samples, so with the same seed and settings the live samples are the
//! batch samples, bit for bit (a sample does not depend on the blocks it was asked for in).
//! The stream runs [`LATENCY_S`] behind the model (a P wave precedes its beat).
//!
//! * **Off** (`ecg_enabled = false`): the synthesiser skips the samples instead of computing
//!   them ([`EcgSynthesiser::skip_to`]), so switching it on again resumes at once, in step
//!   with the model, and the clean ECG is the batch run's; the noise then differs from it.
//! * **New settings** (rate, noise): from the next sample on, without a gap
//!   ([`EcgSynthesiser::reconfigure`]); the noise restarts from the seed.
//! * **Restart** (`reset`, `preset`): the old run's last samples, which no later beat can
//!   change, are flushed as one last block; the new run's stream starts at sample 0 with the
//!   new run's seed.

use crate::ecg::{
    EcgConfigError, EcgSample, EcgStreamError, EcgSynthesiser, Respiration, LATENCY_S,
};
use crate::model::Beat;
use crate::ports::EcgSettings;

/// The stream's lead name, as a WFDB record of the same signal names it
/// (`wfdb::SignalSpec::ecg_mv`): one synthetic lead with ECGSYN's morphology, from no
/// particular electrode placement.
pub const LEAD: &str = "ECG";
/// The samples' unit.
pub const UNIT: &str = "mV";

/// The samples one tick released, in index order.
#[derive(Debug, Clone, PartialEq)]
pub struct EcgBlock {
    /// Number of the first sample since the run started.
    pub first_index: u64,
    /// Its simulated time, s.
    pub first_t_s: f64,
    /// Samples per second, Hz.
    pub sample_rate_hz: f64,
    /// The values, mV.
    pub samples_mv: Vec<f64>,
    /// `(position in samples_mv, beat index)` of each sample that carries a model R peak.
    pub r_peaks: Vec<(u32, u64)>,
}

impl EcgBlock {
    fn of(samples: impl Iterator<Item = EcgSample>, sample_rate_hz: f64) -> Option<EcgBlock> {
        let mut block: Option<EcgBlock> = None;
        for sample in samples {
            let block = block.get_or_insert_with(|| EcgBlock {
                first_index: sample.index,
                first_t_s: sample.t_s,
                sample_rate_hz,
                samples_mv: Vec::new(),
                r_peaks: Vec::new(),
            });
            if let Some(beat) = sample.r_peak_beat {
                block.r_peaks.push((block.samples_mv.len() as u32, beat));
            }
            block.samples_mv.push(sample.ecg_mv);
        }
        block
    }
}

/// One patient's ECG stream.
#[derive(Debug, Clone)]
pub struct EcgStream {
    settings: EcgSettings,
    synth: EcgSynthesiser,
}

impl EcgStream {
    /// A stream at t = 0 of a run seeded `seed` that breathes as `respiration`.
    pub fn new(
        settings: EcgSettings,
        seed: u64,
        respiration: Respiration,
    ) -> Result<EcgStream, EcgConfigError> {
        Ok(EcgStream {
            synth: EcgSynthesiser::new(settings.config, seed, respiration)?,
            settings,
        })
    }

    /// The settings in force.
    pub fn settings(&self) -> EcgSettings {
        self.settings
    }

    /// The stream's latency behind the model, s.
    pub fn latency_s(&self) -> f64 {
        LATENCY_S
    }

    /// Takes a beat the model just made. A refusal (beats out of order or behind the stream: a
    /// driver bug) leaves the stream unchanged, the beat missing from the ECG.
    pub fn on_beat(&mut self, beat: &Beat) -> Result<(), EcgStreamError> {
        self.synth.push_beat(beat.into())
    }

    /// The model is at `now_s` with every beat up to it pushed: the samples now final, as a
    /// block when the stream is on and there are any.
    pub fn take_block(&mut self, now_s: f64) -> Option<EcgBlock> {
        self.release(now_s, true)
    }

    /// The samples final at `now_s` as one block (only whole blocks of `block_s` with
    /// `whole_blocks`), or, with the stream off, passed over.
    fn release(&mut self, now_s: f64, whole_blocks: bool) -> Option<EcgBlock> {
        if !self.settings.enabled {
            self.synth.skip_to(now_s);
            return None;
        }
        let rate = self.synth.config().sample_rate_hz;
        let ready = if whole_blocks {
            let block_samples = (self.settings.block_s * rate).round().max(1.0) as u64;
            self.synth.ready_in_blocks(now_s, block_samples)
        } else {
            self.synth.ready(now_s)
        };
        EcgBlock::of(ready, rate)
    }

    /// The model's respiration changed at `now_s`.
    pub fn set_respiration(
        &mut self,
        now_s: f64,
        respiration: Respiration,
    ) -> Result<(), EcgStreamError> {
        self.synth.set_respiration(now_s, respiration)
    }

    /// New settings: on/off at once, rate and noise from the next sample on. A refused
    /// configuration changes nothing.
    pub fn apply(&mut self, settings: EcgSettings) -> Result<(), EcgConfigError> {
        if settings.config != self.settings.config {
            self.synth.reconfigure(settings.config)?;
        }
        self.settings = settings;
        Ok(())
    }

    /// The run ended at `end_s` (a restart follows): its last samples, which no beat can
    /// change any more, as a block when the stream is on.
    pub fn finish_run(&mut self, end_s: f64) -> Option<EcgBlock> {
        self.release(end_s + LATENCY_S, false)
    }

    /// A new run at t = 0, seeded `seed`, breathing as `respiration`.
    pub fn restart(&mut self, seed: u64, respiration: Respiration) {
        // The settings were checked when they were taken, so this cannot fail; if it did, the
        // old stream would go on (and refuse the new run's early beats) rather than panic.
        if let Ok(synth) = EcgSynthesiser::new(self.settings.config, seed, respiration) {
            self.synth = synth;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ecg::EcgConfig;
    use crate::model::{Params, Preset, Simulation};

    fn on() -> EcgSettings {
        EcgSettings {
            enabled: true,
            config: EcgConfig {
                noise_mv: 0.05,
                ..EcgConfig::default()
            },
            block_s: 0.0,
        }
    }

    /// Runs a model for `ticks` ticks of `steps` steps, feeding the stream and collecting its
    /// blocks; `between(tick, stream, sim)` runs before each tick.
    fn run(
        stream: &mut EcgStream,
        sim: &mut Simulation,
        ticks: u64,
        steps: u64,
        mut between: impl FnMut(u64, &mut EcgStream, &Simulation),
    ) -> Vec<EcgBlock> {
        let mut blocks = Vec::new();
        for tick in 0..ticks {
            between(tick, stream, sim);
            for _ in 0..steps {
                if let Some(beat) = sim.step().unwrap() {
                    stream.on_beat(&beat).unwrap();
                }
            }
            blocks.extend(stream.take_block(sim.time_s()));
        }
        blocks
    }

    fn model() -> Simulation {
        Simulation::new(Params::preset(Preset::Printed), 5).unwrap()
    }

    fn samples(blocks: &[EcgBlock]) -> Vec<(u64, f64)> {
        blocks
            .iter()
            .flat_map(|b| {
                (b.first_index..)
                    .zip(b.samples_mv.iter().copied())
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    #[test]
    fn the_blocks_are_the_batch_stream_cut_into_ticks() {
        let mut sim = model();
        let respiration = Respiration::of(sim.params());
        let mut stream = EcgStream::new(on(), 5, respiration).unwrap();
        let blocks = run(&mut stream, &mut sim, 600, 10, |_, _, _| {});
        // the batch way: the synthesiser after every step
        let mut batch_sim = model();
        let mut synth = EcgSynthesiser::new(on().config, 5, respiration).unwrap();
        let mut batch = Vec::new();
        for _ in 0..6000 {
            if let Some(beat) = batch_sim.step().unwrap() {
                synth.push_beat((&beat).into()).unwrap();
            }
            batch.extend(synth.ready(batch_sim.time_s()));
        }
        let live = samples(&blocks);
        assert_eq!(live.len(), batch.len());
        assert!(live.len() > 2700, "{}", live.len());
        for ((index, mv), sample) in live.iter().zip(&batch) {
            assert_eq!(
                (*index, mv.to_bits()),
                (sample.index, sample.ecg_mv.to_bits())
            );
        }
        let peaks: Vec<u64> = blocks
            .iter()
            .flat_map(|b| b.r_peaks.iter().map(|&(_, beat)| beat))
            .collect();
        let batch_peaks: Vec<u64> = batch.iter().filter_map(|s| s.r_peak_beat).collect();
        assert_eq!(peaks, batch_peaks);
        assert!(!peaks.is_empty());
        for block in &blocks {
            for &(offset, beat) in &block.r_peaks {
                let index = block.first_index + u64::from(offset);
                assert_eq!(
                    batch[index as usize].r_peak_beat,
                    Some(beat),
                    "sample {index}"
                );
            }
        }
    }

    #[test]
    fn a_block_period_groups_the_same_samples_into_whole_blocks() {
        let per_tick = {
            let mut sim = model();
            let mut stream = EcgStream::new(on(), 5, Respiration::of(sim.params())).unwrap();
            run(&mut stream, &mut sim, 600, 10, |_, _, _| {})
        };
        // 50 ms at 500 Hz: 25 samples; ticks of 10 ms and of 70 ms (several blocks per tick)
        for steps in [10, 70] {
            let mut sim = model();
            let settings = EcgSettings {
                block_s: 0.05,
                ..on()
            };
            let mut stream = EcgStream::new(settings, 5, Respiration::of(sim.params())).unwrap();
            let blocks = run(&mut stream, &mut sim, 6000 / steps, steps, |_, _, _| {});
            let end_s = sim.time_s();
            let mut all = blocks.clone();
            all.extend(stream.finish_run(end_s));
            for block in &blocks {
                assert_eq!(block.first_index % 25, 0, "{steps}-step ticks");
                assert_eq!(block.samples_mv.len() % 25, 0, "{steps}-step ticks");
            }
            let per_block_tick = if steps == 10 { 1 } else { 2 };
            assert!(blocks
                .iter()
                .all(|b| b.samples_mv.len() <= 25 * per_block_tick));
            // final at 6.0 s (5.95 s): samples 0 ..= 2750 (2725), of which whole blocks: 2750
            // (2725)
            let released: usize = blocks.iter().map(|b| b.samples_mv.len()).sum();
            assert_eq!(released, if steps == 10 { 2750 } else { 2725 });
            if steps == 10 {
                assert_eq!(blocks.len(), 110);
            }
            // the same samples and R peaks as one block per tick, bit for bit, up to where
            // the per-tick stream stopped
            let (a, b) = (samples(&per_tick), samples(&all));
            assert!(b.len() >= a.len());
            for (x, y) in a.iter().zip(&b) {
                assert_eq!((x.0, x.1.to_bits()), (y.0, y.1.to_bits()));
            }
            let peaks = |blocks: &[EcgBlock]| -> Vec<(u64, u64)> {
                blocks
                    .iter()
                    .flat_map(|b| {
                        b.r_peaks
                            .iter()
                            .map(|&(o, beat)| (b.first_index + u64::from(o), beat))
                            .collect::<Vec<_>>()
                    })
                    .collect()
            };
            let (pa, pb) = (peaks(&per_tick), peaks(&all));
            assert!(!pa.is_empty());
            assert_eq!(pa[..], pb[..pa.len()]);
        }
    }

    #[test]
    fn off_publishes_nothing_and_on_again_resumes_in_step_with_the_model() {
        let mut sim = model();
        let mut stream = EcgStream::new(on(), 5, Respiration::of(sim.params())).unwrap();
        let blocks = run(&mut stream, &mut sim, 500, 10, |tick, stream, _| {
            let enabled = !(100..300).contains(&tick);
            stream
                .apply(EcgSettings {
                    enabled,
                    ..stream.settings()
                })
                .unwrap();
        });
        let live = samples(&blocks);
        let gap = live.windows(2).position(|w| w[1].0 != w[0].0 + 1).unwrap();
        // off from 1.0 s, on again at 3.0 s: the samples up to 0.5 s, then those after 2.5 s
        assert_eq!(live[gap].0, 250);
        assert_eq!(live[gap + 1].0, 1251);
        assert!(live.windows(2).skip(gap + 1).all(|w| w[1].0 == w[0].0 + 1));
        assert_eq!(live.last().unwrap().0, 2250);
    }

    #[test]
    fn a_new_rate_takes_effect_without_a_gap_and_a_bad_one_changes_nothing() {
        let mut sim = model();
        let mut stream = EcgStream::new(on(), 5, Respiration::of(sim.params())).unwrap();
        let bad = EcgSettings {
            config: EcgConfig {
                sample_rate_hz: 50.0,
                ..on().config
            },
            ..on()
        };
        assert!(stream.apply(bad).is_err());
        assert_eq!(stream.settings(), on());
        let blocks = run(&mut stream, &mut sim, 300, 10, |tick, stream, _| {
            if tick == 150 {
                let fast = EcgSettings {
                    config: EcgConfig {
                        sample_rate_hz: 1000.0,
                        ..on().config
                    },
                    ..on()
                };
                stream.apply(fast).unwrap();
            }
        });
        let times: Vec<f64> = blocks
            .iter()
            .flat_map(|b| {
                (0..b.samples_mv.len()).map(|k| b.first_t_s + k as f64 / b.sample_rate_hz)
            })
            .collect();
        let steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(steps.iter().all(|&dt| dt > 0.0 && dt <= 0.002 + 1e-12));
        assert!(steps.iter().any(|&dt| (dt - 0.001).abs() < 1e-9));
        assert_eq!(blocks.last().unwrap().sample_rate_hz, 1000.0);
    }

    #[test]
    fn a_restart_flushes_the_old_run_to_its_end_and_starts_again_at_zero() {
        let mut sim = model();
        let mut stream = EcgStream::new(on(), 5, Respiration::of(sim.params())).unwrap();
        let blocks = run(&mut stream, &mut sim, 200, 10, |_, _, _| {});
        let end_s = sim.time_s();
        let last = stream.finish_run(end_s).unwrap();
        let last_index = last.first_index + last.samples_mv.len() as u64 - 1;
        assert_eq!(last_index, (end_s * 500.0).round() as u64);
        let before = samples(&blocks).last().unwrap().0;
        assert_eq!(last.first_index, before + 1);
        stream.restart(6, Respiration::off());
        let mut sim = model();
        let blocks = run(&mut stream, &mut sim, 100, 10, |_, _, _| {});
        assert_eq!(blocks[0].first_index, 0);
    }
}

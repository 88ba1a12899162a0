//! The streaming synthesiser: fed the model's beats (and respiration changes) as the simulation
//! advances, it emits samples up to `now − LATENCY_S`, each stamped with its true time.
//!
//! A P wave precedes its R peak, and the R peak is the model's beat, known only when the model
//! reaches it. So sample n (at `t_n = n / f_s`) is final once every beat up to
//! `t_n + lead` is known; the stream holds samples back by [`LATENCY_S`] ≥ that lead. The driver
//! (batch run or live node) calls, after each model step or tick:
//!
//! 1. [`EcgSynthesiser::push_beat`] for the beat the step returned, if any;
//! 2. [`EcgSynthesiser::ready`] with the model's current time, and takes the samples it yields.
//!
//! A sample's value depends only on its index, the beats and the noise sequence (drawn in index
//! order), never on when or in what blocks it was asked for: a live stream cut into publish
//! periods and a batch run give the same samples, bit for bit, for the same seed.
//!
//! A live stream can also be paused and its settings changed while it runs:
//! [`EcgSynthesiser::skip_to`] passes over samples without computing them (a node whose `ecg`
//! topic is off), and [`EcgSynthesiser::reconfigure`] takes new settings from the next sample
//! on (a new rate or noise level). Either keeps the beats, so the clean ECG after it is still
//! exactly the batch run's; only the noise sequence then differs from a run that never paused
//! or changed (it is not drawn for skipped samples, and restarts from the seed on a change).

use std::collections::VecDeque;

use crate::model::Beat;

use super::config::EcgConfig;
use super::error::{EcgConfigError, EcgStreamError};
use super::morphology::{Morphology, Wave};
use super::noise::MeasurementNoise;
use super::oscillator::Oscillator;
use super::respiration::Respiration;

/// How far the stream runs behind the model, s: the earliest wave of a beat (the P wave, 5σ
/// before its centre) starts [`Morphology::lead_s`] ≈ 0.366 s before the R peak; rounded up to
/// a round figure a live subscriber can be told.
pub const LATENCY_S: f64 = 0.5;

/// Room for the beats whose waves can overlap one sample (latency + longest T wave over the
/// shortest RR) without allocating.
const BEAT_CAPACITY: usize = 16;

/// Samples computed at a time, into a buffer of the synthesiser's own (no allocation): a caller
/// that takes a block gets it computed wave by wave over the whole block (a tight loop of two
/// multiplications and an addition per wave and sample) instead of sample by sample through
/// every beat and wave.
const CHUNK_SAMPLES: usize = 128;

/// An `r_sample` no sample has.
const NO_SAMPLE: u64 = u64::MAX;

/// A model beat as the ECG needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcgBeat {
    /// The model's beat index.
    pub index: u64,
    /// R peak time (the model's beat instant t_i), s.
    pub t_s: f64,
    /// The RR interval this beat ends, s: it shapes the beat's T wave.
    pub rr_interval_s: f64,
}

impl From<&Beat> for EcgBeat {
    fn from(beat: &Beat) -> Self {
        EcgBeat {
            index: beat.index,
            t_s: beat.t_s,
            rr_interval_s: beat.rr_interval_s,
        }
    }
}

/// One ECG sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcgSample {
    /// Sample number since t = 0: the sample is at `index / sample_rate_hz`.
    pub index: u64,
    /// Its time, s of simulated time.
    pub t_s: f64,
    /// The lead's voltage, mV.
    pub ecg_mv: f64,
    /// The model beat whose R peak is nearest this sample (`round(t_R·f_s) = index`), if any.
    pub r_peak_beat: Option<u64>,
}

/// A wave placed in absolute time, evaluated on the sample grid by an exact recurrence.
///
/// A Gaussian `g(t) = A exp(−x²/2)`, `x = (t − c)/σ`, sampled every `h = 1/f_s`, obeys
/// `g_{n+1} = g_n · r_n` and `r_{n+1} = r_n · q` with `r_n = exp(−x_n d − d²/2)`,
/// `q = exp(−d²)`, `d = h/σ` (expand `x_{n+1}² − x_n²`). So the wave costs three `exp` at its
/// *anchor*, the first sample at or after the start of its support (sample 0 if it starts
/// before t = 0), and two multiplications per sample after that, instead of an `exp` per sample
/// (which was most of the synthesiser's time). A sample's value depends only on the wave, the
/// rate and its index, never on which samples were asked for: a skipped stretch is walked over
/// by the same recurrence, and a new rate anchors the wave again on the new grid, so the values
/// are those of a stream run at that rate throughout. Against the closed form the rounding
/// grows with the square of the samples since the anchor (`r` drifts by about an ulp per
/// sample, and `g` sums that drift): over the longest support (10σ of the T wave, ≈ 800
/// samples at 1000 Hz and RR 2 s) the worst seen is 1.0·10⁻¹² of the wave's amplitude (the
/// unit test compares the two at 125, 500 and 1000 Hz and allows 10⁻¹⁰), i.e. about 10⁻¹² mV:
/// nine orders of magnitude below the 1-µV step of a WFDB record.
#[derive(Debug, Clone, Copy)]
struct PlacedWave {
    centre_s: f64,
    inv_width_per_s: f64,
    amplitude_mv: f64,
    start_s: f64,
    end_s: f64,
    /// The recurrence's sample; [`NO_SAMPLE`] until anchored (and after a rate change).
    at_index: u64,
    /// `g` at `at_index`, mV.
    value_mv: f64,
    /// `r` at `at_index`.
    ratio: f64,
    /// `q`.
    ratio_step: f64,
    /// The first and last sample (at the anchored rate) inside the support: `t_n` ≥ the
    /// start (or n = 0) and `t_n` ≤ the end; valid while anchored.
    first_index: u64,
    last_index: u64,
}

impl PlacedWave {
    fn of(wave: &Wave, t_r_s: f64) -> PlacedWave {
        PlacedWave {
            centre_s: t_r_s + wave.centre_s,
            inv_width_per_s: 1.0 / wave.width_s,
            amplitude_mv: wave.amplitude_mv,
            start_s: t_r_s + wave.start_s(),
            end_s: t_r_s + wave.end_s(),
            at_index: NO_SAMPLE,
            value_mv: 0.0,
            ratio: 0.0,
            ratio_step: 0.0,
            first_index: 0,
            last_index: 0,
        }
    }

    /// Adds the wave to `clean_mv[k]`, the sample `from + k`, for every sample of the chunk
    /// inside its support. Chunks must come in increasing index order until
    /// [`Self::forget_rate`] (a chunk may start anywhere after the last: the recurrence walks
    /// over the gap).
    #[inline]
    fn add_to(&mut self, from: u64, clean_mv: &mut [f64], rate_hz: f64) {
        if self.at_index == NO_SAMPLE {
            self.anchor(rate_hz);
        }
        let lo = self.first_index.max(from);
        let hi = self.last_index.min(from + clean_mv.len() as u64 - 1);
        if lo > hi {
            return;
        }
        debug_assert!(self.at_index <= lo, "samples out of order");
        while self.at_index < lo {
            self.step();
        }
        let (mut value, mut ratio, step) = (self.value_mv, self.ratio, self.ratio_step);
        let out = &mut clean_mv[(lo - from) as usize..=(hi - from) as usize];
        out[0] += value;
        for slot in &mut out[1..] {
            value *= ratio;
            ratio *= step;
            *slot += value;
        }
        self.value_mv = value;
        self.ratio = ratio;
        self.at_index = hi;
    }

    /// One sample on.
    #[inline]
    fn step(&mut self) {
        self.value_mv *= self.ratio;
        self.ratio *= self.ratio_step;
        self.at_index += 1;
    }

    /// Starts the recurrence at the first sample (at `rate_hz`) at or after the support's start.
    #[cold]
    fn anchor(&mut self, rate_hz: f64) {
        let index = first_index_at_or_after(self.start_s.max(0.0), rate_hz);
        self.first_index = index;
        // the last sample at or before the end: the one before the first after it (none when
        // the support ends before sample `index`, which `add_to` then never reaches)
        self.last_index = first_index_after(self.end_s, rate_hz).saturating_sub(1);
        if self.last_index < index {
            self.last_index = 0;
            self.first_index = 1;
        }
        let t_s = index as f64 / rate_hz;
        let x = (t_s - self.centre_s) * self.inv_width_per_s;
        let d = self.inv_width_per_s / rate_hz;
        self.at_index = index;
        self.value_mv = self.amplitude_mv * libm::exp(-0.5 * x * x);
        self.ratio = libm::exp(-x * d - 0.5 * d * d);
        self.ratio_step = libm::exp(-d * d);
    }

    /// The sample grid changed: anchor again at the next sample.
    fn forget_rate(&mut self) {
        self.at_index = NO_SAMPLE;
    }

    /// The wave at sample `index` alone, mV (0 outside its support), for the tests.
    #[cfg(test)]
    fn at(&mut self, index: u64, rate_hz: f64) -> f64 {
        let mut value = [0.0];
        self.add_to(index, &mut value, rate_hz);
        value[0]
    }

    /// The closed form at `t_s`, mV: what the recurrence computes, for the tests.
    #[cfg(test)]
    fn closed_form(&self, t_s: f64) -> f64 {
        if t_s < self.start_s || t_s > self.end_s {
            return 0.0;
        }
        let x = (t_s - self.centre_s) * self.inv_width_per_s;
        self.amplitude_mv * libm::exp(-0.5 * x * x)
    }
}

/// The first sample index (at `rate_hz`) whose time `index / rate_hz` is at or after `t_s`.
fn first_index_at_or_after(t_s: f64, rate_hz: f64) -> u64 {
    let time = |n: u64| n as f64 / rate_hz;
    let mut n = (t_s * rate_hz).ceil().max(0.0) as u64;
    while n > 0 && time(n - 1) >= t_s {
        n -= 1;
    }
    while time(n) < t_s {
        n += 1;
    }
    n
}

/// The first sample index (at `rate_hz`) whose time `index / rate_hz` is after `t_s`.
fn first_index_after(t_s: f64, rate_hz: f64) -> u64 {
    let time = |n: u64| n as f64 / rate_hz;
    // `as` truncates toward 0 and takes negatives to 0: the floor here, without a call
    let mut n = (t_s * rate_hz) as u64;
    while n > 0 && time(n - 1) > t_s {
        n -= 1;
    }
    while time(n) <= t_s {
        n += 1;
    }
    n
}

/// A beat's waves with what the stream needs to place them.
#[derive(Debug, Clone, Copy)]
struct LiveBeat {
    index: u64,
    /// R peak time, s.
    t_s: f64,
    /// The sample marked as its R peak: the nearest one, `round(t_R·f_s)`; [`NO_SAMPLE`] once
    /// that sample is out (a [`EcgSynthesiser::reconfigure`] must not mark it twice).
    r_sample: u64,
    waves: [PlacedWave; 5],
    /// Support of the waves, absolute times, s.
    start_s: f64,
    end_s: f64,
}

/// ρ at consecutive sample indices: `−cos(2π f_r t + 2Δφ_p)`, the model's `2R(t)² − 1`
/// ([`Respiration::rho`]), from an [`Oscillator`] (a sin per sample costs as much as the rest
/// of the sample).
#[derive(Debug, Clone, Copy)]
struct Breathing(Option<Oscillator>);

impl Breathing {
    fn of(respiration: &Respiration, config: &EcgConfig) -> Breathing {
        Breathing(respiration.on.then(|| {
            Oscillator::new(
                respiration.hz / config.sample_rate_hz,
                2.0 * respiration.phase_rad,
            )
        }))
    }

    #[inline]
    fn rho(&mut self, index: u64) -> f64 {
        match &mut self.0 {
            Some(osc) => -osc.at(index).0,
            None => 0.0,
        }
    }
}

/// Samples computed and not yet yielded: `ecg_mv[k]` is sample `from + k`, for `k < len`.
#[derive(Debug, Clone)]
struct Chunk {
    from: u64,
    len: usize,
    ecg_mv: [f64; CHUNK_SAMPLES],
    r_peak_beat: [Option<u64>; CHUNK_SAMPLES],
}

impl Chunk {
    fn empty() -> Chunk {
        Chunk {
            from: 0,
            len: 0,
            ecg_mv: [0.0; CHUNK_SAMPLES],
            r_peak_beat: [None; CHUNK_SAMPLES],
        }
    }

    /// One past the last sample computed.
    fn end(&self) -> u64 {
        self.from + self.len as u64
    }

    /// Forgets the samples computed (they will be computed again if asked for).
    fn clear(&mut self) {
        self.from = 0;
        self.len = 0;
    }
}

/// The synthesiser of one lead. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct EcgSynthesiser {
    config: EcgConfig,
    morphology: Morphology,
    respiration: Respiration,
    breathing: Breathing,
    /// Respiration changes not yet in force: (from time s, settings).
    pending_respiration: VecDeque<(f64, Respiration)>,
    beats: VecDeque<LiveBeat>,
    last_beat_s: f64,
    /// Every beat up to this time has been pushed, s.
    known_s: f64,
    next_index: u64,
    noise: MeasurementNoise,
    /// Seed of `noise`, kept to restart it on [`Self::reconfigure`].
    seed: u64,
    /// Samples from `next_index` on computed ahead by [`Ready`] (all of them final).
    chunk: Chunk,
}

impl EcgSynthesiser {
    /// A synthesiser at t = 0 with `config` (checked first), noise seeded by `seed`, breathing
    /// as `respiration`.
    pub fn new(
        config: EcgConfig,
        seed: u64,
        respiration: Respiration,
    ) -> Result<EcgSynthesiser, EcgConfigError> {
        config.validate()?;
        Ok(EcgSynthesiser {
            noise: MeasurementNoise::new(&config, seed),
            config,
            morphology: Morphology::ecgsyn(),
            breathing: Breathing::of(&respiration, &config),
            respiration,
            pending_respiration: VecDeque::with_capacity(4),
            beats: VecDeque::with_capacity(BEAT_CAPACITY),
            last_beat_s: f64::NEG_INFINITY,
            known_s: 0.0,
            next_index: 0,
            seed,
            chunk: Chunk::empty(),
        })
    }

    /// The settings in force.
    pub fn config(&self) -> &EcgConfig {
        &self.config
    }

    /// The beat shapes in use.
    pub fn morphology(&self) -> &Morphology {
        &self.morphology
    }

    /// The time of sample `index`, s (`index / f_s`, never a running sum).
    #[inline]
    pub fn sample_time_s(&self, index: u64) -> f64 {
        index as f64 / self.config.sample_rate_hz
    }

    /// The index of the next sample [`Self::ready`] will yield.
    pub fn next_index(&self) -> u64 {
        self.next_index
    }

    /// Adds a model beat. Beats must come in time order and not before the time last passed to
    /// [`Self::ready`]; a refused beat changes nothing.
    pub fn push_beat(&mut self, beat: EcgBeat) -> Result<(), EcgStreamError> {
        if !(beat.t_s.is_finite() && beat.rr_interval_s.is_finite() && beat.rr_interval_s > 0.0) {
            return Err(EcgStreamError::BadBeat {
                index: beat.index,
                t_s: beat.t_s,
                rr_interval_s: beat.rr_interval_s,
            });
        }
        if beat.t_s <= self.last_beat_s {
            return Err(EcgStreamError::OutOfOrder {
                index: beat.index,
                t_s: beat.t_s,
                previous_s: self.last_beat_s,
            });
        }
        if beat.t_s < self.known_s {
            return Err(EcgStreamError::Late {
                what: "beat",
                t_s: beat.t_s,
                known_s: self.known_s,
            });
        }
        let waves = self
            .morphology
            .beat(beat.rr_interval_s)
            .map(|w| PlacedWave::of(&w, beat.t_s));
        self.beats.push_back(LiveBeat {
            index: beat.index,
            t_s: beat.t_s,
            r_sample: (beat.t_s * self.config.sample_rate_hz).round() as u64,
            start_s: waves
                .iter()
                .map(|w| w.start_s)
                .fold(f64::INFINITY, f64::min),
            end_s: waves
                .iter()
                .map(|w| w.end_s)
                .fold(f64::NEG_INFINITY, f64::max),
            waves,
        });
        self.last_beat_s = beat.t_s;
        Ok(())
    }

    /// Changes the breathing from `from_s` on (the model's respiration was switched then).
    pub fn set_respiration(
        &mut self,
        from_s: f64,
        respiration: Respiration,
    ) -> Result<(), EcgStreamError> {
        if from_s.is_nan() || from_s < self.known_s {
            return Err(EcgStreamError::Late {
                what: "respiration change",
                t_s: from_s,
                known_s: self.known_s,
            });
        }
        self.pending_respiration.push_back((from_s, respiration));
        Ok(())
    }

    /// Declares every beat up to `now_s` pushed and yields the samples that are now final: those
    /// at or before `now_s − LATENCY_S` not yielded yet.
    pub fn ready(&mut self, now_s: f64) -> Ready<'_> {
        if now_s > self.known_s {
            self.known_s = now_s;
        }
        let end_index = self.final_end();
        Ready {
            synth: self,
            end_index,
        }
    }

    /// Like [`Self::ready`], but yields only whole blocks: the final samples up to the last
    /// index that is a multiple of `block_samples` (≥ 1), the rest waiting for a later call.
    /// A live stream publishes one message per block instead of one per call: the same
    /// samples, in fewer messages.
    pub fn ready_in_blocks(&mut self, now_s: f64, block_samples: u64) -> Ready<'_> {
        if now_s > self.known_s {
            self.known_s = now_s;
        }
        let end = self.final_end();
        let block_samples = block_samples.max(1);
        Ready {
            end_index: end - end % block_samples,
            synth: self,
        }
    }

    /// Declares every beat up to `now_s` pushed, like [`Self::ready`], and passes over the
    /// samples that are now final without computing them: they are never yielded, and the
    /// noise is not drawn for them. Returns how many were skipped. For a stream whose output
    /// is off for a while: it keeps the beats and its place, at no cost per sample.
    pub fn skip_to(&mut self, now_s: f64) -> u64 {
        if now_s > self.known_s {
            self.known_s = now_s;
        }
        let until_s = self.known_s - LATENCY_S;
        let next = self.first_index_after(until_s);
        if next <= self.next_index {
            return 0;
        }
        let skipped = next - self.next_index;
        self.next_index = next;
        self.chunk.clear();
        self.forget_before(self.sample_time_s(next));
        skipped
    }

    /// Takes `config` from the next sample not yet yielded on: the stream goes on at the new
    /// rate from the first sample at or after that sample's time (no gap, no sample twice),
    /// the beats it holds are kept (a beat whose R-peak sample is already out is not marked
    /// again; one whose nearest sample at the new rate would come before the switch is marked
    /// on the first sample after it), and the noise restarts from the seed. A refused
    /// `config` changes nothing.
    pub fn reconfigure(&mut self, config: EcgConfig) -> Result<(), EcgConfigError> {
        config.validate()?;
        let from_s = self.sample_time_s(self.next_index);
        let released = self.next_index;
        for beat in &mut self.beats {
            if beat.r_sample < released {
                beat.r_sample = NO_SAMPLE;
            }
        }
        self.config = config;
        self.next_index = self.first_index_at_or_after(from_s);
        self.chunk.clear();
        for wave in self.beats.iter_mut().flat_map(|b| b.waves.iter_mut()) {
            wave.forget_rate();
        }
        for beat in self.beats.iter_mut().filter(|b| b.r_sample != NO_SAMPLE) {
            let nearest = (beat.t_s * config.sample_rate_hz).round() as u64;
            beat.r_sample = nearest.max(self.next_index);
        }
        self.breathing = Breathing::of(&self.respiration, &config);
        self.noise = MeasurementNoise::new(&config, self.seed);
        Ok(())
    }

    /// One past the last final sample: the first index after `known_s − LATENCY_S`.
    #[inline]
    fn final_end(&self) -> u64 {
        let until_s = self.known_s - LATENCY_S;
        // the samples computed ahead are final already; a driver calling every few ms finds a
        // few more (none on half the calls of one that calls every 1-ms step at 500 Hz): walk
        // to them, a division each, rather than search from the time
        let from = self.next_index.max(self.chunk.end());
        (from..from + 8)
            .find(|&n| self.sample_time_s(n) > until_s)
            .unwrap_or_else(|| self.first_index_after(until_s))
    }

    /// The first sample index whose time is after `t_s`.
    fn first_index_after(&self, t_s: f64) -> u64 {
        first_index_after(t_s, self.config.sample_rate_hz)
    }

    /// The first sample index whose time is at or after `t_s`.
    fn first_index_at_or_after(&self, t_s: f64) -> u64 {
        first_index_at_or_after(t_s, self.config.sample_rate_hz)
    }

    /// Puts the respiration changes due by `t_s` in force and drops the beats that end
    /// before it: the state for a sample at `t_s`.
    fn forget_before(&mut self, t_s: f64) {
        while let Some(&(from_s, respiration)) = self.pending_respiration.front() {
            if from_s > t_s {
                break;
            }
            self.respiration = respiration;
            self.breathing = Breathing::of(&respiration, &self.config);
            self.pending_respiration.pop_front();
        }
        while self.beats.front().is_some_and(|b| b.end_s < t_s) {
            self.beats.pop_front();
        }
    }

    /// Computes samples `from..to` (`from` = `next_index`, at most [`CHUNK_SAMPLES`], all
    /// final) into the chunk, stopping early at a respiration change. Each sample gets exactly
    /// the operations, in the order, a sample-by-sample evaluation gives it: the waves of every
    /// beat, beat by beat and P to T, summed onto 0, then `(1 + m ρ) · clean + b ρ + noise`.
    fn render(&mut self, from: u64, to: u64) {
        debug_assert!(from == self.next_index && from < to);
        let t_from_s = self.sample_time_s(from);
        self.forget_before(t_from_s);
        // a respiration change due within the chunk ends it there
        let to = match self.pending_respiration.front() {
            Some(&(change_s, _)) => to.min(self.first_index_at_or_after(change_s).max(from + 1)),
            None => to,
        };
        let t_last_s = self.sample_time_s(to - 1);
        let rate_hz = self.config.sample_rate_hz;
        let (modulation, baseline_mv) = (
            self.config.respiratory_modulation,
            self.config.respiratory_baseline_mv,
        );
        let len = (to - from) as usize;
        let chunk = &mut self.chunk;
        chunk.from = from;
        chunk.len = len;
        let clean_mv = &mut chunk.ecg_mv[..len];
        clean_mv.fill(0.0);
        chunk.r_peak_beat[..len].fill(None);
        for beat in &mut self.beats {
            if t_last_s < beat.start_s {
                break; // this beat and every later one start later
            }
            for wave in &mut beat.waves {
                wave.add_to(from, clean_mv, rate_hz);
            }
            if (from..to).contains(&beat.r_sample) {
                chunk.r_peak_beat[(beat.r_sample - from) as usize] = Some(beat.index);
            }
        }
        for (index, value) in (from..to).zip(clean_mv.iter_mut()) {
            let rho = self.breathing.rho(index);
            *value = (1.0 + modulation * rho) * *value + baseline_mv * rho + self.noise.next(index);
        }
    }

    /// Yields sample `next_index` from the chunk and moves on.
    #[inline]
    fn take(&mut self) -> EcgSample {
        let index = self.next_index;
        let k = (index - self.chunk.from) as usize;
        self.next_index += 1;
        EcgSample {
            index,
            t_s: self.sample_time_s(index),
            ecg_mv: self.chunk.ecg_mv[k],
            r_peak_beat: self.chunk.r_peak_beat[k],
        }
    }
}

/// The samples [`EcgSynthesiser::ready`] releases, in index order.
///
/// Dropped before it is exhausted, it leaves the rest for a later call (samples it computed
/// ahead are kept and yielded then).
pub struct Ready<'a> {
    synth: &'a mut EcgSynthesiser,
    /// Release the samples before this index (all final).
    end_index: u64,
}

impl Iterator for Ready<'_> {
    type Item = EcgSample;

    #[inline]
    fn next(&mut self) -> Option<EcgSample> {
        let synth = &mut *self.synth;
        let index = synth.next_index;
        if index >= self.end_index {
            return None;
        }
        if index >= synth.chunk.end() {
            let to = self.end_index.min(index + CHUNK_SAMPLES as u64);
            synth.render(index, to);
        }
        Some(synth.take())
    }
}

#[cfg(test)]
mod tests;

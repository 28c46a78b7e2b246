//! The sensor model of a sweep's `sensors` section: what a record reports from each channel as a
//! real instrument would see it — white noise, a quantizer, and a per-record gain error and
//! offset — seeded and counter-based, so the measurement of record `id`, channel `c` is a pure
//! function of (seed, id, c) and shards, `--resume` and `merge` stay byte-identical.
//!
//! Applied on the host to the kernel's clean results (`docs/DATASETS.md` § "Sensor model"):
//! - harmonics analytically (`../shared/reference/measurement-and-identification.md` §2–3): the
//!   DFT of N = steps per revolution × recorded revolutions samples of x_n = (1 + g) s_n + o + e_n,
//!   e_n white of variance σ_eff² = σ² + Δ²/12 (σ the noise rms, Δ the quantization step), has
//!   complex kX (k ≥ 1) of (1 + g) X_k plus independent N(0, 2σ_eff²/N) parts, and a mean of
//!   (1 + g) m + o plus N(0, σ_eff²/N). The quantizer counts as white noise only when the noise
//!   dithers it (σ ≥ Δ/2): settings below that are refused (a sub-step harmonic would vanish,
//!   which no Gaussian model shows). `tests/measured.rs` checks the route against sampling a noisy,
//!   quantized signal and taking its DFT over 10 000 seeds.
//! - peak-to-peak and orbits per sample: the last revolution is rebuilt from 0X…8X at the steps
//!   per revolution, measured sample by sample (gain, offset, noise, quantizer), and its
//!   peak-to-peak's growth over the clean rebuilt one is added to the kernel's peak-to-peak; orbit
//!   samples are the same measured samples, the clean orbit value in place of the rebuilt one.

use crate::channels::ChannelKind;
use crate::draws::{hash3, mix64, uniform};
use crate::error::{Error, Result};
use crate::reduced::run::{ChannelHarmonics, ReducedRun};
use serde::{Deserialize, Serialize};

/// One sensor kind's settings (SI units of its channels: m for probes, A for current sensors).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// White noise, rms per sample over the sampled band [m or A], ≥ 0.
    pub noise_rms: f64,
    /// Quantization step [m or A], ≥ 0 (0: none); at most 2 × `noise_rms` (the dithered regime).
    pub resolution: f64,
    /// Standard deviation of the per-record gain error [-], in [0, 0.5].
    pub gain_std: f64,
    /// Standard deviation of the per-record offset [m or A], ≥ 0.
    pub offset_std: f64,
}

/// Defaults of the AMB journal probes and the node probe (eddy-current probes; sources in
/// `docs/DATASETS.md`): 0.1 µm rms noise, a 16-bit converter over a 2 mm linear range
/// (30.5 nm), 2 % gain (a ±5 % scale-factor tolerance as 2.5 σ), 5 µm offset.
pub const PROBE_DEFAULT: SensorSpec = SensorSpec { noise_rms: 1e-7, resolution: 2e-3 / 65536.0, gain_std: 0.02, offset_std: 5e-6 };

/// Defaults of the AMB coil-current sensors (closed-loop Hall or shunt with isolated amplifier;
/// sources in `docs/DATASETS.md`): 2 mA rms noise, a 16-bit converter over ±10 A (0.305 mA),
/// 0.5 % gain, 5 mA offset.
pub const CURRENT_DEFAULT: SensorSpec = SensorSpec { noise_rms: 2e-3, resolution: 20.0 / 65536.0, gain_std: 0.005, offset_std: 5e-3 };

/// No sensor (the clean value).
pub const CLEAN: SensorSpec = SensorSpec { noise_rms: 0.0, resolution: 0.0, gain_std: 0.0, offset_std: 0.0 };

/// The `sensors` section: one sensor kind per channel kind (a kind left out takes its default;
/// give every field 0 for a clean channel).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSpec {
    /// Seed of every draw (default: `sample.seed`, or 0 for a grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Also write the clean simulator values of the measured channels, as `clean_`-prefixed
    /// copies (a clean channel is written under its `clean_` name anyway, once:
    /// `crate::dataset::columns::written_channels`).
    #[serde(default)]
    pub clean_columns: bool,
    /// Displacement probes at the AMB journals (`amb{a}_y`, `amb{a}_z`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amb_probe: Option<SensorSpec>,
    /// Displacement probes at `run.node` (`node_y`, `node_z`, `node_axial`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node_probe: Option<SensorSpec>,
    /// Coil-current sensors (`amb{a}_current_y`, `amb{a}_current_z`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<SensorSpec>,
    /// Torsion at `run.node` (`node_torsion`, rad; default: clean — no torsional sensor is
    /// modelled —, so its columns are `clean_node_torsion_…`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsion: Option<SensorSpec>,
}

/// Validated sensors of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    /// Seed.
    pub seed: u64,
    /// Write `clean_` columns too.
    pub clean_columns: bool,
    /// Per kind: AMB probe, node probe, current, torsion.
    pub amb_probe: SensorSpec,
    /// Node probe.
    pub node_probe: SensorSpec,
    /// Current sensor.
    pub current: SensorSpec,
    /// Torsion.
    pub torsion: SensorSpec,
}

fn check(field: &str, s: &SensorSpec) -> Result<()> {
    let bad = |f: &str, v: f64, why: &str| Err(Error::invalid(format!("{field}.{f}"), v, why.to_string()));
    for (f, v) in [("noise_rms", s.noise_rms), ("resolution", s.resolution), ("offset_std", s.offset_std)] {
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            return bad(f, v, "must be in [0, 1] (SI units of the channel: m or A)");
        }
    }
    if !(s.gain_std.is_finite() && (0.0..=0.5).contains(&s.gain_std)) {
        return bad("gain_std", s.gain_std, "must be in [0, 0.5]");
    }
    if s.resolution > 2.0 * s.noise_rms {
        return bad(
            "resolution",
            s.resolution,
            &format!(
                "must be at most 2 x noise_rms ({}): below that the noise no longer dithers the quantizer and a harmonic smaller than a step vanishes, which the analytic sensor model cannot show",
                2.0 * s.noise_rms
            ),
        );
    }
    Ok(())
}

impl Sensors {
    /// Validate `spec` (`default_seed`: the sample's seed).
    pub fn new(spec: &SensorsSpec, default_seed: u64) -> Result<Self> {
        let s = Sensors {
            seed: spec.seed.unwrap_or(default_seed),
            clean_columns: spec.clean_columns,
            amb_probe: spec.amb_probe.unwrap_or(PROBE_DEFAULT),
            node_probe: spec.node_probe.unwrap_or(PROBE_DEFAULT),
            current: spec.current.unwrap_or(CURRENT_DEFAULT),
            torsion: spec.torsion.unwrap_or(CLEAN),
        };
        for (f, k) in [("amb_probe", &s.amb_probe), ("node_probe", &s.node_probe), ("current", &s.current), ("torsion", &s.torsion)] {
            check(&format!("sensors.{f}"), k)?;
        }
        Ok(s)
    }

    /// The sensor of a channel of kind `kind`.
    pub fn of(&self, kind: ChannelKind) -> &SensorSpec {
        match kind {
            ChannelKind::Current => &self.current,
            ChannelKind::Torsion => &self.torsion,
            ChannelKind::NodeProbe => &self.node_probe,
            ChannelKind::AmbProbe => &self.amb_probe,
        }
    }
}

/// Noise rms of a sensor with its quantizer counted as white noise: σ_eff = √(σ² + Δ²/12).
pub fn effective_rms(s: &SensorSpec) -> f64 {
    (s.noise_rms * s.noise_rms + s.resolution * s.resolution / 12.0).sqrt()
}

/// Mean amplitude of an absent harmonic (k ≥ 1) over N samples: the Rician mean at ν = 0,
/// σ_eff √(2/N) √(π/2) = σ_eff √(π/N) — the noise floor a healthy rotor's 2X and 3X show.
pub fn noise_floor(s: &SensorSpec, samples: usize) -> f64 {
    effective_rms(s) * (std::f64::consts::PI / samples as f64).sqrt()
}

/// Stream tags of the draws of one (record, channel).
const GAIN: u64 = 0;
const OFFSET: u64 = 1;
/// Harmonic k's two draws start at slot 2 + 2k.
const HARMONIC: u64 = 2;
/// Sample n of the rebuilt last revolution uses slot SAMPLE + n.
const SAMPLE: u64 = 1 << 20;

/// A standard normal draw for (seed, record, channel, slot): Box–Muller on two counter-based
/// uniforms (the cosine branch only, so every slot is independent of every other).
pub fn normal(seed: u64, record: u64, channel: u64, slot: u64) -> f64 {
    let key = mix64(record.wrapping_mul(0x9e3779b97f4a7c15) ^ channel.wrapping_add(0x5e5e_0000_0000_0001));
    let stream = hash3(seed, 0x5e1501, key);
    let u1 = uniform(seed, stream, 2 * slot);
    let u2 = uniform(seed, stream, 2 * slot + 1);
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Round `x` to the quantizer of step `q` (none for q = 0).
fn quantize(x: f64, q: f64) -> f64 {
    if q > 0.0 {
        (x / q).round() * q
    } else {
        x
    }
}

/// Measure one channel of record `id` (channel index `c`, `samples_per_rev` and `record_revs` of
/// the run): harmonics, peak-to-peak and orbit as the sensor `s` reports them.
pub fn measure(
    ch: &ChannelHarmonics,
    s: &SensorSpec,
    seed: u64,
    id: u64,
    c: u64,
    samples_per_rev: usize,
    record_revs: usize,
) -> ChannelHarmonics {
    if *s == CLEAN {
        return ch.clone();
    }
    let n = (samples_per_rev * record_revs) as f64;
    let rms = effective_rms(s);
    let gain = 1.0 + s.gain_std * normal(seed, id, c, GAIN);
    let offset = s.offset_std * normal(seed, id, c, OFFSET);
    let mut out = ch.clone();
    for (k, h) in out.harmonics.iter_mut().enumerate() {
        let slot = HARMONIC + 2 * k as u64;
        if k == 0 {
            h.amplitude = gain * h.amplitude + offset + rms / n.sqrt() * normal(seed, id, c, slot);
        } else {
            let sd = rms * (2.0 / n).sqrt();
            let (re, im) = (gain * h.amplitude * h.phase.cos(), gain * h.amplitude * h.phase.sin());
            let (re, im) = (re + sd * normal(seed, id, c, slot), im + sd * normal(seed, id, c, slot + 1));
            h.amplitude = re.hypot(im);
            h.phase = im.atan2(re);
        }
    }
    // The last revolution rebuilt from the clean harmonics, measured sample by sample.
    let m = samples_per_rev;
    let rebuilt = |j: usize| -> f64 {
        let th = std::f64::consts::TAU * j as f64 / m as f64;
        ch.harmonics.iter().enumerate().map(|(k, h)| if k == 0 { h.amplitude } else { h.amplitude * (k as f64 * th + h.phase).cos() }).sum()
    };
    let read = |j: usize, clean: f64| quantize(gain * clean + offset + s.noise_rms * normal(seed, id, c, SAMPLE + j as u64), s.resolution);
    let (mut lo, mut hi, mut clo, mut chi) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for j in 0..m {
        let x = rebuilt(j);
        let y = read(j, x);
        (lo, hi, clo, chi) = (lo.min(y), hi.max(y), clo.min(x), chi.max(x));
    }
    out.peak_to_peak = gain.abs() * ch.peak_to_peak + ((hi - lo) - gain.abs() * (chi - clo));
    let p = ch.orbit.len();
    out.orbit = ch.orbit.iter().enumerate().map(|(j, &x)| read(j * m / p.max(1), x)).collect();
    out
}

/// The run as the sensors of `sensors` report it for record `id` (channels in `channel_columns`
/// order: the run's displacement channels, then its currents).
pub fn measure_run(run: &ReducedRun, sensors: &Sensors, columns: &[String], id: usize) -> ReducedRun {
    let mut out = run.clone();
    let nd = run.displacement.len();
    for (c, name) in columns.iter().enumerate() {
        let ch = if c < nd { &mut out.displacement[c] } else { &mut out.current[c - nd] };
        *ch = measure(ch, sensors.of(ChannelKind::of(name)), sensors.seed, id as u64, c as u64, run.steps_per_rev, run.record_revs);
    }
    out
}

//! Counter-based sampling: every draw is a pure function of (seed, sample index, dimension), so
//! any sample, chunk or shard of a sweep can be recomputed alone, in any order, on any backend.
//!
//! Three designs over the unit cube [0, 1)^d:
//! - `random`: independent uniforms from a 64-bit hash of (seed, index, dimension);
//! - `lhs` (Latin hypercube, McKay, Beckman & Conover 1979): dimension d of sample i is
//!   (π_d(i) + u) / n with π_d a keyed pseudo-random permutation of 0..n (Kensler 2013,
//!   "Correlated Multi-Jittered Sampling", `permute`, with cycle walking) and u a hashed uniform,
//!   so each of the n strata of every dimension holds exactly one sample;
//! - `sobol`: the Sobol' sequence (direction numbers of Joe & Kuo 2008, `new-joe-kuo-6.21201`,
//!   first [`SOBOL_DIMS`] dimensions) with hash-based Owen scrambling (Burley 2020, "Practical
//!   Hash-based Owen Scrambling", JCGT 9(4)), seeded per dimension. Owen scrambling keeps the
//!   (t, m, s)-net structure, so 2^m points stay stratified in every elementary interval the
//!   unscrambled net is.
//!
//! The unit values are mapped to parameters by [`Distribution`] (uniform, log-uniform, truncated
//! normal, integers, a choice from a list).

use serde::{Deserialize, Serialize};

/// SplitMix64's finalizer (Steele, Lea & Flood 2014): a bijective 64-bit mixer.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// A 64-bit hash of (seed, stream, index).
pub fn hash3(seed: u64, stream: u64, index: u64) -> u64 {
    mix64(mix64(mix64(seed ^ 0x9e3779b97f4a7c15).wrapping_add(stream) ^ 0x632be59bd9b4e019).wrapping_add(index))
}

/// A uniform in [0, 1) with 53 random bits from (seed, stream, index).
pub fn uniform(seed: u64, stream: u64, index: u64) -> f64 {
    (hash3(seed, stream, index) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Kensler's keyed permutation of 0..len (`len` ≥ 1): the image of `i` under a pseudo-random
/// bijection chosen by `key` (cycle walking on the next power of two).
pub fn permute(i: u32, len: u32, key: u32) -> u32 {
    debug_assert!(len >= 1 && i < len);
    let p = key;
    let mut w = len - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    let mut i = i;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | p >> 27);
        i = i.wrapping_mul(0x6935fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dcb303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e501cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860a3df);
        i &= w;
        i ^= i >> 5;
        if i < len {
            break;
        }
    }
    ((i as u64 + p as u64) % len as u64) as u32
}

/// Dimensions the Sobol' design has (direction numbers below).
pub const SOBOL_DIMS: usize = 21;

/// Joe & Kuo (2008) `new-joe-kuo-6.21201`, dimensions 2…21: (degree s, coefficients a, initial
/// m_1…m_s). Dimension 1 is the van der Corput sequence. Each polynomial is checked to be
/// primitive over GF(2) and each m_k odd and below 2^k in the tests.
pub const JOE_KUO: [(u32, u32, &[u32]); SOBOL_DIMS - 1] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]),
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),
];

/// The 32 direction numbers v_1…v_32 (as 32-bit fractions) of Sobol' dimension `dim` (0-based).
pub fn sobol_directions(dim: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if dim == 0 {
        for (k, x) in v.iter_mut().enumerate() {
            *x = 1u32 << (31 - k);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[dim - 1];
    let s = s as usize;
    for k in 0..s.min(32) {
        v[k] = m[k] << (31 - k);
    }
    for k in s..32 {
        let mut x = v[k - s] ^ (v[k - s] >> s);
        for j in 1..s {
            if (a >> (s - 1 - j)) & 1 == 1 {
                x ^= v[k - j];
            }
        }
        v[k] = x;
    }
    v
}

/// Point `index` of the unscrambled Sobol' sequence in dimension `dim`, as a 32-bit fraction.
pub fn sobol_bits(index: u32, v: &[u32; 32]) -> u32 {
    let mut x = 0u32;
    let mut i = index;
    let mut k = 0;
    while i != 0 {
        if i & 1 == 1 {
            x ^= v[k];
        }
        i >>= 1;
        k += 1;
    }
    x
}

/// Laine & Karras' nested-uniform-scramble hash on reversed bits (Burley 2020, listing 3).
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50b47c);
    x ^= x.wrapping_mul(0xb82f1e52);
    x ^= x.wrapping_mul(0xc7afe638);
    x ^= x.wrapping_mul(0x8d22f6e6);
    x
}

/// Owen scrambling of a 32-bit fraction (Burley 2020, `nested_uniform_scramble`).
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    laine_karras(x.reverse_bits(), seed).reverse_bits()
}

/// How the unit-cube points are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Independent uniforms.
    Random,
    /// Latin hypercube.
    Lhs,
    /// Owen-scrambled Sobol'.
    Sobol,
}

/// A design: method, seed, sample count and dimension count. `unit(i, d)` is the d-th
/// coordinate of sample i in [0, 1).
#[derive(Debug, Clone)]
pub struct Design {
    /// Method.
    pub method: Method,
    /// Seed.
    pub seed: u64,
    /// Samples.
    pub count: u32,
    /// Sobol' direction numbers per dimension (empty for the other methods).
    directions: Vec<[u32; 32]>,
    /// Per-dimension keys: the LHS permutation's, or the Sobol' scramble seed.
    keys: Vec<u32>,
    /// The Sobol' index shuffle.
    shuffle: u32,
}

impl Design {
    /// A design of `count` samples over `dims` dimensions (Sobol': at most [`SOBOL_DIMS`]).
    pub fn new(method: Method, seed: u64, count: u32, dims: usize) -> Self {
        let directions = if method == Method::Sobol { (0..dims).map(sobol_directions).collect() } else { Vec::new() };
        let keys = (0..dims as u64)
            .map(|d| match method {
                Method::Lhs => hash3(seed, 0x4c48_5300 + d, 0) as u32,
                Method::Sobol => hash3(seed, 0x536f_626f + 1 + d, 0) as u32,
                Method::Random => 0,
            })
            .collect();
        Design { method, seed, count, directions, keys, shuffle: hash3(seed, 0x536f_626f, 0) as u32 }
    }

    /// Coordinate `d` of sample `i`, in [0, 1).
    pub fn unit(&self, i: u32, d: usize) -> f64 {
        // (cell + u) / n and (bits + tail) / 2^32 can round up to 1.0: keep the contract [0, 1).
        self.raw(i, d).min(1.0 - f64::EPSILON / 2.0)
    }

    fn raw(&self, i: u32, d: usize) -> f64 {
        let stream = d as u64;
        match self.method {
            Method::Random => uniform(self.seed, stream, i as u64),
            Method::Lhs => {
                let cell = permute(i, self.count, self.keys[d]);
                let u = uniform(self.seed, 0x4c48_5300_0000 + stream, i as u64);
                (cell as f64 + u) / self.count as f64
            }
            Method::Sobol => {
                // One shuffle of the index for the whole design (Burley §4), then an Owen
                // scramble per dimension.
                let j = owen_scramble(i, self.shuffle);
                let bits = sobol_bits(j, &self.directions[d]);
                let x = owen_scramble(bits, self.keys[d]);
                // 32 bits plus a hashed tail below them, so values are not on a 2^-32 lattice.
                let tail = uniform(self.seed, 0x536f_0000_0000 + stream, i as u64);
                (x as f64 + tail) / 4294967296.0
            }
        }
    }
}

/// How a unit value becomes a parameter value.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Uniform on [lo, hi].
    Uniform([f64; 2]),
    /// Log-uniform on [lo, hi] (0 < lo ≤ hi): uniform in ln x.
    LogUniform([f64; 2]),
    /// Normal with `mean` and `std`, truncated to [min, max] (inverse-CDF on the truncated range).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        std: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Integers lo…hi inclusive, equally likely.
    Integers([i64; 2]),
    /// One of the listed values, equally likely.
    Choice(Vec<f64>),
}

impl Distribution {
    /// The value at unit coordinate `u` ∈ [0, 1).
    pub fn at(&self, u: f64) -> f64 {
        match self {
            Distribution::Uniform([a, b]) => a + (b - a) * u,
            Distribution::LogUniform([a, b]) => (a.ln() + (b.ln() - a.ln()) * u).exp().clamp(*a, *b),
            Distribution::Normal { mean, std, min, max } => {
                let (pa, pb) = (normal_cdf((min - mean) / std), normal_cdf((max - mean) / std));
                let p = (pa + (pb - pa) * u).clamp(1e-300, 1.0 - 1e-16);
                (mean + std * normal_quantile(p)).clamp(*min, *max)
            }
            Distribution::Integers([a, b]) => {
                let n = (b - a + 1) as f64;
                (*a + ((u * n).floor() as i64).min(b - a)) as f64
            }
            Distribution::Choice(v) => v[((u * v.len() as f64).floor() as usize).min(v.len() - 1)],
        }
    }

    /// The smallest and largest value it can give.
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            Distribution::Uniform([a, b]) | Distribution::LogUniform([a, b]) => (*a, *b),
            Distribution::Normal { min, max, .. } => (*min, *max),
            Distribution::Integers([a, b]) => (*a as f64, *b as f64),
            Distribution::Choice(v) => v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x))),
        }
    }

    /// Check the distribution's own parameters; `Err(message)` says what is wrong.
    pub fn check(&self) -> std::result::Result<(), String> {
        let fin = |x: f64| x.is_finite();
        match self {
            Distribution::Uniform([a, b]) if !(fin(*a) && fin(*b) && a <= b) => Err("uniform [lo, hi] needs finite lo <= hi".into()),
            Distribution::LogUniform([a, b]) if !(fin(*a) && fin(*b) && *a > 0.0 && a <= b) => {
                Err("log_uniform [lo, hi] needs 0 < lo <= hi, finite".into())
            }
            Distribution::Normal { mean, std, min, max }
                if !(fin(*mean) && fin(*std) && *std > 0.0 && fin(*min) && fin(*max) && min < max) =>
            {
                Err("normal needs finite mean, std > 0 and min < max".into())
            }
            Distribution::Integers([a, b]) if a > b => Err("integers [lo, hi] needs lo <= hi".into()),
            Distribution::Choice(v) if v.is_empty() || v.iter().any(|x| !x.is_finite()) => {
                Err("choice needs at least one finite value".into())
            }
            _ => Ok(()),
        }
    }
}

/// Standard normal CDF Φ(x) from erfc (W. J. Cody's rational approximations are overkill here:
/// the Numerical Recipes `erfcc` Chebyshev fit has relative error < 1.2e-7 everywhere, far below
/// what a sampling design needs).
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.26551223
            + t * (1.00002368
                + t * (0.37409196
                    + t * (0.09678418
                        + t * (-0.18628806
                            + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
            .exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// Standard normal quantile Φ⁻¹(p), 0 < p < 1 (Acklam's rational approximation, relative error
/// 1.15e-9).
#[allow(clippy::excessive_precision)]
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] =
        [-3.969683028665376e1, 2.209460984245205e2, -2.759285104469687e2, 1.383577518672690e2, -3.066479806614716e1, 2.506628277459239];
    const B: [f64; 5] = [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    const C: [f64; 6] =
        [-7.784894002430293e-3, -3.223964580411365e-1, -2.400758277161838, -2.549732539343734, 4.374664141464968, 2.938163982698783];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let pl = 0.02425;
    if p < pl {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - pl {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    }
}

//! The depth families that `identify`'s search runs ([`super::family`]): the element scan of the
//! local stage ([`scan`]: each crack of a refined fit moved to every other element) and the
//! two-crack starts ([`second_crack`]: a second crack added to a one-crack fit anywhere).

use super::family::Family;
use super::forward::{Candidate, CrackGuess};
use super::prior::Prior;
use std::f64::consts::PI;

/// The element scan around a refined candidate: each crack in turn moved to every other free
/// element of the prior, its depth varied around its own, the other cracks kept; the family
/// moving crack i is matched against reference i (the candidate without crack i: a crack
/// farther from the bending moment's peak needs more depth for the same harmonics).
pub fn scan(c: &Candidate, prior: &Prior) -> Vec<Family> {
    let mut out = Vec::new();
    for i in 0..c.cracks.len() {
        for e in prior.elements[0]..=prior.elements[1] {
            if c.cracks.iter().any(|g| g.element == e) {
                continue;
            }
            let mut v = c.clone();
            v.cracks[i].element = e;
            out.push(Family::new(v, e, c.cracks[i].a_over_d, prior).matched(i));
        }
    }
    out
}

/// Depth around which a second crack is tried ([`second_crack`]): its families run at a/D 0.12,
/// 0.2 and 0.32 where the prior holds them (moved into it where not), the depths of a crack that
/// shows in the harmonics without dominating them.
const SECOND_CRACK_DEPTH: f64 = 0.2;

/// Two-crack starts from a one-crack fit `c1`: a second crack in every other element of the
/// prior, its depth varied around [`SECOND_CRACK_DEPTH`], its angle the first's plus 0°, 90°,
/// 180° and 270°.
pub fn second_crack(c1: &Candidate, prior: &Prior) -> Vec<Family> {
    let mut out = Vec::new();
    let g0 = &c1.cracks[0];
    for e in prior.elements[0]..=prior.elements[1] {
        if e == g0.element {
            continue;
        }
        for da in [0.0, 0.5, 1.0, 1.5].map(|f| f * PI) {
            let mut v = c1.clone();
            v.cracks.push(CrackGuess { element: e, a_over_d: SECOND_CRACK_DEPTH, angle: super::fit::wrap(g0.angle + da) });
            out.push(Family::new(v, e, SECOND_CRACK_DEPTH, prior));
        }
    }
    out
}

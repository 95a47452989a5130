#![allow(dead_code)]
//! What the core's property tests share: a seeded runner that counts what each case checked (and
//! what it could not), so that nothing is skipped in silence.
use std::cell::RefCell;
use std::collections::BTreeMap;

use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};

/// Counts and worst values gathered over a run, by name.
#[derive(Clone, Debug, Default)]
pub struct Tally {
    counts: BTreeMap<&'static str, usize>,
    worst: BTreeMap<&'static str, f64>,
}

impl Tally {
    /// Counts one `what`.
    pub fn count(&mut self, what: &'static str) {
        *self.counts.entry(what).or_default() += 1;
    }

    /// Keeps the largest `value` of `what`.
    pub fn worst(&mut self, what: &'static str, value: f64) {
        let w = self.worst.entry(what).or_insert(0.0);
        *w = w.max(value);
    }

    /// How many `what`.
    pub fn get(&self, what: &str) -> usize {
        self.counts.get(what).copied().unwrap_or(0)
    }

    /// The largest value of `what` (0 when none).
    pub fn max(&self, what: &str) -> f64 {
        self.worst.get(what).copied().unwrap_or(0.0)
    }

    /// Asserts that `part` is at most `share` of `whole`, naming both.
    pub fn at_most(&self, name: &str, part: &str, whole: &str, share: f64) {
        let (p, w) = (self.get(part), self.get(whole));
        assert!(
            p as f64 <= share * w as f64,
            "{name}: {p} {part} of {w} {whole}, more than {:.1} %",
            100.0 * share
        );
    }

    fn merge(&mut self, other: Tally) {
        for (k, v) in other.counts {
            *self.counts.entry(k).or_default() += v;
        }
        for (k, v) in other.worst {
            self.worst(k, v);
        }
    }
}

/// The number of cases: `default`, or `PROPTEST_CASES` where set.
pub fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(default)
}

/// Runs `check` on `cases` values of `strategy` with a fixed seed, gathering a [`Tally`] of the
/// cases that passed; prints it, fails with the smallest failing value, and returns it for the
/// caller's assertions on the shares. Rejections are not used: a case that checks nothing says so
/// in the tally.
pub fn run<S: Strategy>(
    name: &str,
    cases: u32,
    strategy: S,
    check: impl Fn(S::Value, &mut Tally) -> Result<(), TestCaseError>,
) -> Tally {
    let mut runner = TestRunner::new(ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(2018),
        max_global_rejects: 0,
        ..ProptestConfig::default()
    });
    let total = RefCell::new(Tally::default());
    let result = runner.run(&strategy, |v| {
        let mut t = Tally::default();
        check(v, &mut t)?;
        t.count("cases");
        total.borrow_mut().merge(t);
        Ok(())
    });
    let total = total.into_inner();
    eprintln!("{name}: {:?} {:?}", total.counts, total.worst);
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
    total
}

/// A fixed-seed xorshift: the same sweep on every run, for the tests that draw their own
/// instances rather than proptest's.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Log-uniform in `[a, b)`.
    pub fn log_range(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + self.unit() * (b.ln() - a.ln())).exp()
    }

    /// Uniform in the cube of half-side `scale`.
    pub fn vector(&mut self, scale: f64) -> vitreous_core::f64::Vec3 {
        vitreous_core::f64::Vec3::new(self.unit() - 0.5, self.unit() - 0.5, self.unit() - 0.5) * 2.0 * scale
    }
}

/// The chapter's drinking glass (Fig. 19): 3 high, radius 1, walls 0.1 thick, a bottom 0.3
/// thick, n = 1.5 in air.
pub fn drinking_glass() -> vitreous_core::f64::Cylinder {
    use vitreous_core::f64::{Cylinder, Vec3, Wall};
    Cylinder::new(
        Vec3::ZERO,
        Vec3::Z,
        3.0,
        1.0,
        Some(Wall {
            thickness: 0.1,
            bottom: 0.3,
        }),
        1.5,
        1.0,
    )
    .expect("a valid drinking glass")
}

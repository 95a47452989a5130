//! Named CPU wall-time laps of one piece of work (a view's preparation), in the order they ran:
//! what `--json` prints so that a slow step is seen, not guessed.
use std::time::Instant;

/// One stage of a piece of work and its CPU wall time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lap {
    /// The stage, in words.
    pub stage: &'static str,
    /// Its milliseconds.
    pub ms: f64,
}

/// A stopwatch that records a [`Lap`] per stage.
#[derive(Clone, Debug)]
pub struct Laps {
    last: Instant,
    laps: Vec<Lap>,
}

impl Default for Laps {
    fn default() -> Self {
        Self::new()
    }
}

impl Laps {
    /// Starts the first stage now.
    pub fn new() -> Self {
        Self {
            last: Instant::now(),
            laps: Vec::new(),
        }
    }

    /// Ends the running stage as `stage` and starts the next.
    pub fn lap(&mut self, stage: &'static str) {
        let now = Instant::now();
        self.laps.push(Lap {
            stage,
            ms: (now - self.last).as_secs_f64() * 1e3,
        });
        self.last = now;
    }

    /// Each stage once, its laps summed, in the order the stages first ran.
    pub fn by_stage(&self) -> Vec<Lap> {
        let mut out: Vec<Lap> = Vec::new();
        for l in &self.laps {
            match out.iter_mut().find(|o| o.stage == l.stage) {
                Some(o) => o.ms += l.ms,
                None => out.push(*l),
            }
        }
        out
    }

    /// The milliseconds of the stages named `stage`.
    pub fn ms(&self, stage: &str) -> f64 {
        self.laps.iter().filter(|l| l.stage == stage).map(|l| l.ms).sum()
    }

    /// The milliseconds of every stage.
    pub fn total_ms(&self) -> f64 {
        self.laps.iter().map(|l| l.ms).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_that_ran_twice_are_summed_in_first_order() {
        let laps = Laps {
            last: Instant::now(),
            laps: vec![
                Lap { stage: "b", ms: 1.0 },
                Lap { stage: "a", ms: 2.0 },
                Lap { stage: "b", ms: 4.0 },
            ],
        };
        assert_eq!(
            laps.by_stage(),
            vec![Lap { stage: "b", ms: 5.0 }, Lap { stage: "a", ms: 2.0 }]
        );
        assert_eq!(laps.ms("b"), 5.0);
        assert_eq!(laps.total_ms(), 7.0);
    }
}

//! Per-stage timing and event counters, built into the engine (as in Rapier).

use std::time::Duration;

/// Cumulative wall-clock time per stage of the step and event counts.
#[derive(Clone, Debug, Default)]
pub struct Counters {
    /// Steps taken.
    pub steps: u64,
    /// Neighbour-list rebuilds (including sub-contact detection).
    pub rebuilds: u64,
    /// Time in neighbour-list rebuilds and sub-contact detection.
    pub rebuild: Duration,
    /// Time in link forces.
    pub links: Duration,
    /// Time in sector-sector contact forces.
    pub contacts: Duration,
    /// Time in wall contact forces.
    pub walls: Duration,
    /// Time scattering interaction forces onto bodies and walls.
    pub scatter: Duration,
    /// Time in integration (kicks, drift, world vertices).
    pub integration: Duration,
}

impl Counters {
    /// Total time accounted for.
    pub fn total(&self) -> Duration {
        self.rebuild + self.links + self.contacts + self.walls + self.scatter + self.integration
    }

    /// One-line human summary.
    pub fn summary(&self) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let per = if self.steps > 0 {
            ms(self.total()) * 1e3 / self.steps as f64
        } else {
            0.0
        };
        format!(
            "steps {} ({:.2} us/step), rebuilds {}; ms: rebuild {:.1}, links {:.1}, contacts {:.1}, walls {:.1}, scatter {:.1}, integration {:.1}",
            self.steps,
            per,
            self.rebuilds,
            ms(self.rebuild),
            ms(self.links),
            ms(self.contacts),
            ms(self.walls),
            ms(self.scatter),
            ms(self.integration)
        )
    }
}

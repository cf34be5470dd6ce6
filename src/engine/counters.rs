//! Per-stage timing and event counters, built into the engine (as in Rapier).

use std::collections::BTreeMap;
use std::time::Duration;

/// Cumulative wall-clock time per stage of the step and event counts.
#[derive(Clone, Debug, Default)]
pub struct Counters {
    /// Steps taken.
    pub steps: u64,
    /// Full neighbour-list rebuilds (including sub-contact detection).
    pub rebuilds: u64,
    /// Refreshes of the lists of the bodies that moved (the others' lists kept).
    pub partial_rebuilds: u64,
    /// Bodies refreshed by those refreshes, in all.
    pub refreshed_bodies: u64,
    /// Steps in which interfaces broke (their pairs are added to the lists without a rebuild).
    pub breaks: u64,
    /// Time in neighbour-list rebuilds and refreshes and sub-contact detection (including the pairs of
    /// broken interfaces).
    pub rebuild: Duration,
    /// Time checking whether motion requires a rebuild (every step).
    pub neighbour_check: Duration,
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
    /// Milliseconds spent per stage, by stage name.
    pub fn stage_ms(&self) -> BTreeMap<String, f64> {
        [
            ("rebuild", self.rebuild),
            ("neighbour_check", self.neighbour_check),
            ("links", self.links),
            ("contacts", self.contacts),
            ("walls", self.walls),
            ("scatter", self.scatter),
            ("integration", self.integration),
        ]
        .into_iter()
        .map(|(k, d)| (k.to_string(), d.as_secs_f64() * 1e3))
        .collect()
    }
}

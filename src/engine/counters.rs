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
    /// Refreshes of the wall contacts after a wall moved by half the skin (body pairs kept).
    pub wall_refreshes: u64,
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
    /// What was counted after `earlier` (these counters at an earlier time): the work of one part of
    /// an engine's life, such as a resumed run's steps without the building of its engine.
    pub fn since(&self, earlier: &Counters) -> Counters {
        Counters {
            steps: self.steps - earlier.steps,
            rebuilds: self.rebuilds - earlier.rebuilds,
            partial_rebuilds: self.partial_rebuilds - earlier.partial_rebuilds,
            refreshed_bodies: self.refreshed_bodies - earlier.refreshed_bodies,
            wall_refreshes: self.wall_refreshes - earlier.wall_refreshes,
            breaks: self.breaks - earlier.breaks,
            rebuild: self.rebuild - earlier.rebuild,
            neighbour_check: self.neighbour_check - earlier.neighbour_check,
            links: self.links - earlier.links,
            contacts: self.contacts - earlier.contacts,
            walls: self.walls - earlier.walls,
            scatter: self.scatter - earlier.scatter,
            integration: self.integration - earlier.integration,
        }
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn since_counts_what_came_after() {
        let earlier = Counters {
            steps: 10,
            rebuilds: 1,
            links: Duration::from_millis(30),
            ..Counters::default()
        };
        let now = Counters {
            steps: 25,
            rebuilds: 3,
            partial_rebuilds: 4,
            links: Duration::from_millis(100),
            ..Counters::default()
        };
        let d = now.since(&earlier);
        assert_eq!((d.steps, d.rebuilds, d.partial_rebuilds), (15, 2, 4));
        assert_eq!(d.links, Duration::from_millis(70));
        assert_eq!(d.stage_ms()["links"], 70.0);
    }
}

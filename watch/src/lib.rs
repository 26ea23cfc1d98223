//! `quad-watch` is `bench watch` (the `bench-watch` binary): a live, read-only view of a
//! running co-simulation. The library owns what the view knows ([`WatchModel`]), fed with the messages the plant and the controller publish
//! (`StateV1`, `ReferenceV1`, `CommandV1`) and nothing else, so it is tested without a terminal
//! or iceoryx2; [`live`] subscribes to the domain's services and runs the terminal loop, and
//! [`view`] draws the model with ratatui.
//!
//! Shown: the tick and simulated time, the clock mode, the rate, the plant instance (a new
//! `plant_id` is a restart), the controller whose command was applied and its instance (the
//! source), the fault `delta` of each rotor (eq. 20), the position error `y - r` (eq. 23) with a
//! short trend, the loop latency (state publish to command publish, from the command's echo of
//! the state's stamp) and the deadline misses.

pub mod live;
pub mod view;

use quad_engine::state::ix;
use quad_wire::Algorithm;
use quad_wire::ipc::{
    CLOCK_LOCKSTEP, CLOCK_REALTIME, CommandV1, NONE, ReferenceV1, STATE_FINAL, StateV1,
};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Trend samples kept (one per refresh).
pub const TREND_LEN: usize = 120;
/// Latency samples kept.
const LATENCY_LEN: usize = 2048;
/// A plant silent this long is called stale.
pub const STALE_AFTER: Duration = Duration::from_secs(2);

/// Where the view stands with the co-simulation.
#[derive(Clone, Debug, PartialEq)]
pub enum Link {
    /// No state seen yet (or the services could not be opened: the reason).
    Waiting(String),
    /// States arriving.
    Live,
    /// The plant published its final state.
    Ended,
    /// No state for a while: the plant is gone or stopped.
    Stale(Duration),
}

/// What the view knows.
#[derive(Clone, Debug)]
pub struct WatchModel {
    pub domain: String,
    pub link: Link,
    /// The latest state, and when it arrived.
    pub state: Option<StateV1>,
    last_state_at: Option<Instant>,
    /// The reference in force (of the current plant).
    pub reference: Option<ReferenceV1>,
    /// Plant instances seen; more than one means restarts.
    pub plants_seen: usize,
    /// Position error `[X Y Z]` per refresh, oldest first.
    pub trend: VecDeque<[f64; 3]>,
    /// State publish to command publish, ns, latest last.
    latency: VecDeque<u64>,
    /// The latest command's compute time, ns.
    pub compute_ns: Option<u64>,
    /// Ticks per second over the last refreshes.
    pub rate: f64,
    rate_mark: Option<(Instant, u64)>,
}

impl WatchModel {
    pub fn new(domain: &str) -> Self {
        Self {
            domain: domain.into(),
            link: Link::Waiting(format!("waiting for a plant on domain {domain}")),
            state: None,
            last_state_at: None,
            reference: None,
            plants_seen: 0,
            trend: VecDeque::with_capacity(TREND_LEN),
            latency: VecDeque::with_capacity(LATENCY_LEN),
            compute_ns: None,
            rate: 0.0,
            rate_mark: None,
        }
    }

    /// A state arrived. A new `plant_id` is a restart: the trend, latency and rate start over.
    pub fn on_state(&mut self, s: StateV1, now: Instant) {
        if self.state.is_none_or(|old| old.plant_id != s.plant_id) {
            self.plants_seen += 1;
            self.trend.clear();
            self.latency.clear();
            self.rate_mark = None;
            self.rate = 0.0;
            if self.reference.is_some_and(|r| r.plant_id != s.plant_id) {
                self.reference = None;
            }
        }
        self.link = if s.flags & STATE_FINAL != 0 {
            Link::Ended
        } else {
            Link::Live
        };
        self.state = Some(s);
        self.last_state_at = Some(now);
    }

    pub fn on_reference(&mut self, r: ReferenceV1) {
        self.reference = Some(r);
    }

    /// A command arrived: its loop latency and compute time.
    pub fn on_command(&mut self, c: CommandV1) {
        if c.publish_ns >= c.state_publish_ns && c.state_publish_ns > 0 {
            if self.latency.len() == LATENCY_LEN {
                self.latency.pop_front();
            }
            self.latency.push_back(c.publish_ns - c.state_publish_ns);
        }
        self.compute_ns = Some(c.compute_ns);
    }

    /// The services could not be opened (or vanished): why.
    pub fn on_disconnect(&mut self, why: String) {
        self.link = Link::Waiting(why);
    }

    /// Once per frame: a trend sample, the rate, and staleness.
    pub fn refresh(&mut self, now: Instant) {
        if let Some(e) = self.position_error() {
            if self.trend.len() == TREND_LEN {
                self.trend.pop_front();
            }
            self.trend.push_back(e);
        }
        if let Some(s) = self.state {
            match self.rate_mark {
                Some((t0, k0)) if now.duration_since(t0) >= Duration::from_millis(500) => {
                    let dt = now.duration_since(t0).as_secs_f64();
                    self.rate = s.tick.saturating_sub(k0) as f64 / dt;
                    self.rate_mark = Some((now, s.tick));
                }
                None => self.rate_mark = Some((now, s.tick)),
                _ => {}
            }
        }
        if let (Link::Live, Some(at)) = (&self.link, self.last_state_at) {
            let idle = now.duration_since(at);
            if idle >= STALE_AFTER {
                self.link = Link::Stale(idle);
                self.rate = 0.0;
            }
        }
        if let (Link::Stale(_), Some(at)) = (&self.link, self.last_state_at) {
            self.link = Link::Stale(now.duration_since(at));
        }
    }

    /// How long since the last state (None before the first).
    pub fn idle(&self, now: Instant) -> Option<Duration> {
        self.last_state_at.map(|t| now.duration_since(t))
    }

    /// `y - r` for X, Y, Z (m), when the reference is known.
    pub fn position_error(&self) -> Option<[f64; 3]> {
        let (s, r) = (self.state?, self.reference?);
        Some([
            s.x[ix::X] - r.r[0],
            s.x[ix::Y] - r.r[1],
            s.x[ix::Z] - r.r[2],
        ])
    }

    /// The latest, median and largest loop latency kept, ns.
    pub fn latency(&self) -> Option<(u64, u64, u64)> {
        let last = *self.latency.back()?;
        let mut v: Vec<u64> = self.latency.iter().copied().collect();
        v.sort_unstable();
        Some((last, v[v.len() / 2], v[v.len() - 1]))
    }

    /// Latency samples kept now.
    pub fn latency_samples(&self) -> usize {
        self.latency.len()
    }

    /// The labelled lines of the status panel, in order.
    pub fn fields(&self) -> Vec<(&'static str, String)> {
        let Some(s) = self.state else {
            return vec![("status", self.status_line())];
        };
        let algorithm = Algorithm::from_code(s.applied_algorithm).map_or("none yet", |a| a.name());
        let source = if s.applied_controller_id == NONE {
            "none".to_string()
        } else {
            format!("controller pid {}", s.applied_controller_id)
        };
        vec![
            ("status", self.status_line()),
            ("tick", format!("{} of {}", s.tick, s.duration_ticks)),
            (
                "time",
                format!("{:.3} s simulated", s.sim_time_ns as f64 * 1e-9),
            ),
            ("clock", clock_name(s.clock).to_string()),
            (
                "rate",
                format!(
                    "{:.0} ticks/s ({:.2}x real time)",
                    self.rate,
                    self.rate / 1000.0
                ),
            ),
            (
                "plant",
                format!(
                    "pid {} ({} restart(s) seen)",
                    s.plant_id,
                    self.plants_seen.saturating_sub(1)
                ),
            ),
            ("controller", algorithm.to_string()),
            ("source", source),
            ("misses", s.misses.to_string()),
            ("events", format!("{} applied", s.events_applied)),
        ]
    }

    fn status_line(&self) -> String {
        match &self.link {
            Link::Waiting(why) => why.clone(),
            Link::Live => "live".into(),
            Link::Ended => "run ended (final state)".into(),
            Link::Stale(d) => format!(
                "no state for {:.1} s: plant stopped or gone; waiting for one",
                d.as_secs_f64()
            ),
        }
    }
}

/// The clock mode in words.
pub fn clock_name(code: u8) -> &'static str {
    match code {
        CLOCK_LOCKSTEP => "lockstep",
        CLOCK_REALTIME => "realtime",
        _ => "unknown",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quad_wire::TICK_PERIOD_NS;

    pub(super) fn state(tick: u64, plant_id: u64) -> StateV1 {
        let mut x = [0.0; 12];
        x[ix::X] = 0.25;
        x[ix::Z] = -0.5;
        StateV1 {
            tick,
            sim_time_ns: tick * TICK_PERIOD_NS,
            publish_ns: 1_000 + tick,
            plant_id,
            x,
            u_applied: [52.0; 4],
            delta: [0.4, 1.0, 1.0, 1.0],
            applied_command_tick: tick.saturating_sub(1),
            applied_controller_id: 77,
            misses: 3,
            events_applied: 1,
            last_event_source: NONE,
            last_event_seq: NONE,
            reference_seq: 1,
            duration_ticks: 20_000,
            applied_algorithm: Algorithm::L1.code(),
            clock: CLOCK_LOCKSTEP,
            flags: 0,
            _pad: [0; 5],
        }
    }

    fn reference(plant_id: u64) -> ReferenceV1 {
        ReferenceV1 {
            seq: 1,
            tick: 0,
            r: [1.0, 0.0, 0.0, 0.0],
            plant_id,
        }
    }

    #[test]
    fn a_state_shows_tick_clock_controller_source_and_misses() {
        let mut m = WatchModel::new("d");
        assert!(matches!(m.link, Link::Waiting(_)));
        m.on_state(state(1234, 9), Instant::now());
        let f = m.fields();
        let get = |k: &str| f.iter().find(|(n, _)| *n == k).unwrap().1.clone();
        assert_eq!(get("tick"), "1234 of 20000");
        assert_eq!(get("clock"), "lockstep");
        assert_eq!(get("controller"), "l1");
        assert_eq!(get("source"), "controller pid 77");
        assert_eq!(get("misses"), "3");
        assert_eq!(m.link, Link::Live);
    }

    #[test]
    fn position_error_needs_the_reference_and_feeds_the_trend() {
        let mut m = WatchModel::new("d");
        let t0 = Instant::now();
        m.on_state(state(1, 9), t0);
        m.refresh(t0);
        assert!(m.trend.is_empty());
        m.on_reference(reference(9));
        m.refresh(t0);
        assert_eq!(m.position_error(), Some([-0.75, 0.0, -0.5]));
        assert_eq!(m.trend.len(), 1);
    }

    #[test]
    fn a_new_plant_id_is_a_restart_and_a_silent_plant_goes_stale() {
        let mut m = WatchModel::new("d");
        let t0 = Instant::now();
        m.on_state(state(5000, 9), t0);
        m.on_reference(reference(9));
        m.refresh(t0);
        m.refresh(t0 + STALE_AFTER);
        assert!(matches!(m.link, Link::Stale(_)), "{:?}", m.link);
        m.on_state(state(3, 10), t0 + STALE_AFTER * 2);
        assert_eq!(m.plants_seen, 2);
        assert_eq!(m.link, Link::Live);
        assert!(
            m.reference.is_none(),
            "the old plant's reference is dropped"
        );
        assert!(m.trend.is_empty());
        let mut last = state(9, 10);
        last.flags = STATE_FINAL;
        m.on_state(last, t0 + STALE_AFTER * 2);
        assert_eq!(m.link, Link::Ended);
    }

    #[test]
    fn latency_is_command_publish_minus_state_publish() {
        let mut m = WatchModel::new("d");
        for (k, lat) in [(1u64, 30_000u64), (2, 10_000), (3, 20_000)] {
            m.on_command(CommandV1 {
                state_publish_ns: TICK_PERIOD_NS * k,
                receive_ns: TICK_PERIOD_NS * k + 1,
                publish_ns: TICK_PERIOD_NS * k + lat,
                compute_ns: 5_000,
                ..CommandV1::unstamped(k, [0.0; 4], 1, 1, 0)
            });
        }
        assert_eq!(m.latency(), Some((20_000, 20_000, 30_000)));
        assert_eq!(m.compute_ns, Some(5_000));
    }
}

//! The terminal loop of `bench watch`: joins the domain as `quad/<domain>/watch` with the same
//! openers as the plant and the controller (so the services' QoS match), holds only subscribers
//! (state, reference, command: it never publishes, so no peer counts it), drains them into the
//! [`WatchModel`] and draws it ten times a second. It may start before the others (the services
//! are opened or created with their usual settings) or after; a plant that restarts shows as a
//! new plant id, and after [`STALE_AFTER`] without a state the services are opened anew, so
//! that a domain whose services vanished is joined again when they come back. The terminal is
//! restored on `q`, Esc, Ctrl-C, SIGINT / SIGTERM, an error or a panic (`ratatui::init`
//! installs the panic hook).

use crate::{STALE_AFTER, WatchModel, view};
use anyhow::{Context, Result};
use iceoryx2::port::subscriber::Subscriber;
use quad_wire::ipc::{self, CommandV1, Domain, Ipc, IpcError, ReferenceV1, StateV1, failed};
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use std::time::{Duration, Instant};

/// How long to wait between two tries to open the services.
const RETRY: Duration = Duration::from_millis(500);
/// Frame period.
const FRAME: Duration = Duration::from_millis(100);
/// At most this many samples are taken from one subscriber per frame.
const DRAIN: usize = 4096;

/// The three subscribers of the view.
struct Ports {
    state: Subscriber<Ipc, StateV1, ()>,
    reference: Subscriber<Ipc, ReferenceV1, ()>,
    command: Subscriber<Ipc, CommandV1, ()>,
}

impl Ports {
    fn open(d: &Domain) -> Result<Self, IpcError> {
        Ok(Self {
            state: ipc::subscriber(&d.state_service()?, "cannot create the state subscriber")?,
            reference: ipc::subscriber(
                &d.reference_service()?,
                "cannot create the reference subscriber",
            )?,
            command: ipc::subscriber(
                &d.command_service()?,
                "cannot create the command subscriber",
            )?,
        })
    }

    /// Everything that arrived since the last frame, into the model.
    fn drain(&self, m: &mut WatchModel, now: Instant) -> Result<(), IpcError> {
        for _ in 0..DRAIN {
            let Some(r) = self
                .reference
                .receive()
                .map_err(failed("receiving the reference"))?
            else {
                break;
            };
            m.on_reference(*r);
        }
        let mut latest = None;
        for _ in 0..DRAIN {
            let Some(s) = self
                .state
                .receive()
                .map_err(failed("receiving the state"))?
            else {
                break;
            };
            latest = Some(*s);
        }
        if let Some(s) = latest {
            m.on_state(s, now);
        }
        for _ in 0..DRAIN {
            let Some(c) = self
                .command
                .receive()
                .map_err(failed("receiving the command"))?
            else {
                break;
            };
            m.on_command(*c);
        }
        Ok(())
    }
}

/// Runs the view of `domain` until `q`, Esc, Ctrl-C or a signal.
pub fn run(domain: &str) -> Result<()> {
    let d =
        Domain::join(domain, "watch").with_context(|| format!("cannot join domain {domain}"))?;
    let mut terminal = ratatui::init();
    let result = event_loop(&mut terminal, &d);
    ratatui::restore();
    result
}

fn quit(e: &Event) -> bool {
    let Event::Key(k) = e else { return false };
    k.kind == KeyEventKind::Press
        && (matches!(k.code, KeyCode::Char('q') | KeyCode::Esc)
            || (k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL)))
}

fn event_loop(terminal: &mut ratatui::DefaultTerminal, d: &Domain) -> Result<()> {
    let mut model = WatchModel::new(&d.names.domain);
    let mut ports: Option<Ports> = None;
    let mut last_try: Option<Instant> = None;
    loop {
        let now = Instant::now();
        if ports.is_none() && last_try.is_none_or(|t| now.duration_since(t) >= RETRY) {
            last_try = Some(now);
            match Ports::open(d) {
                Ok(p) => ports = Some(p),
                Err(e) => model.on_disconnect(format!("cannot open the services: {e}")),
            }
        }
        if let Some(p) = &ports {
            if let Err(e) = p.drain(&mut model, now) {
                model.on_disconnect(e.to_string());
                ports = None;
            } else if model.idle(now).is_some_and(|i| i >= STALE_AFTER)
                && last_try.is_none_or(|t| now.duration_since(t) >= STALE_AFTER)
            {
                // Silent for a while: let go of the services and open them anew, so a plant
                // that comes back on fresh services is seen.
                ports = None;
            }
        }
        model.refresh(now);
        terminal.draw(|f| view::draw(f, &model))?;
        if event::poll(FRAME)? && quit(&event::read()?) {
            return Ok(());
        }
        if quad_wire::ipc::shutdown_requested() {
            return Ok(());
        }
    }
}

//! Drawing the [`WatchModel`] with ratatui: the status fields (tick, clock, rate, plant,
//! controller and source, misses), one gauge per rotor for `delta` (eq. 20), the position
//! error with a trend per axis, and the loop latency.

use crate::WatchModel;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style, Stylize};
use ratatui::text::Line;
use ratatui::widgets::{Block, Gauge, Paragraph, Sparkline};

/// One frame.
pub fn draw(f: &mut Frame, m: &WatchModel) {
    let title = format!(" bench watch: domain {} (q or Ctrl-C to quit) ", m.domain);
    let outer = Block::bordered().title(title.bold());
    let area = outer.inner(f.area());
    f.render_widget(outer, f.area());
    let [top, faults, error, latency] = Layout::vertical([
        Constraint::Length(12),
        Constraint::Length(6),
        Constraint::Length(8),
        Constraint::Min(3),
    ])
    .areas(area);
    let lines: Vec<Line> = m
        .fields()
        .into_iter()
        .map(|(k, v)| Line::from(vec![format!("{k:>11}: ").bold(), v.into()]))
        .collect();
    f.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" loop ")),
        top,
    );
    draw_faults(f, m, faults);
    draw_error(f, m, error);
    let text: Vec<Line> = match (m.latency(), m.compute_ns) {
        (Some((last, median, max)), Some(c)) => vec![
            Line::from(format!(
                "state publish -> command publish: last {:.1} us, median {:.1} us, max {:.1} us",
                last as f64 / 1e3,
                median as f64 / 1e3,
                max as f64 / 1e3,
            )),
            Line::from(format!(
                "over the last {} commands; compute of the last: {:.1} us",
                m.latency_samples(),
                c as f64 / 1e3
            )),
        ],
        _ => vec![Line::from("no command seen yet")],
    };
    let block = Block::bordered().title(" loop latency ");
    f.render_widget(Paragraph::new(text).block(block), latency);
}

/// One gauge per rotor: the fraction of thrust left.
fn draw_faults(f: &mut Frame, m: &WatchModel, area: Rect) {
    let block = Block::bordered().title(" rotor faults: delta (fraction of thrust left, eq. 20) ");
    let inner = block.inner(area);
    f.render_widget(block, area);
    let rows = Layout::vertical([Constraint::Length(1); 4]).split(inner);
    for (i, row) in rows.iter().enumerate() {
        let delta = m.state.map_or(1.0, |s| s.delta[i]);
        let color = if delta < 1.0 {
            Color::Red
        } else {
            Color::Green
        };
        let g = Gauge::default()
            .gauge_style(Style::default().fg(color))
            .ratio(delta.clamp(0.0, 1.0))
            .label(format!("rotor {}: delta = {delta:.3}", i + 1));
        f.render_widget(g, *row);
    }
}

/// The position error now, and its trend (|error| in mm, one sample per frame).
fn draw_error(f: &mut Frame, m: &WatchModel, area: Rect) {
    let now = match m.position_error() {
        Some(e) => format!(
            " position error y - r: X {:+.4} m, Y {:+.4} m, Z {:+.4} m ",
            e[0], e[1], e[2]
        ),
        None => " position error: waiting for the state and the reference ".into(),
    };
    let block = Block::bordered().title(now);
    let inner = block.inner(area);
    f.render_widget(block, area);
    let rows = Layout::vertical([Constraint::Length(2); 3]).split(inner);
    for (axis, row) in rows.iter().enumerate() {
        let data: Vec<u64> = m
            .trend
            .iter()
            .map(|e| (e[axis].abs() * 1000.0).round() as u64)
            .collect();
        let peak = data.iter().max().copied().unwrap_or(0);
        let [label, spark] =
            Layout::horizontal([Constraint::Length(22), Constraint::Min(10)]).areas(*row);
        let name = ["X", "Y", "Z"][axis];
        f.render_widget(
            Paragraph::new(format!("{name} trend, max {peak} mm")),
            label,
        );
        let s = Sparkline::default()
            .data(&data)
            .max(peak.max(1))
            .style(Style::default().fg(Color::Cyan));
        f.render_widget(s, spark);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::state;
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use std::time::Instant;

    fn screen(m: &WatchModel) -> String {
        let mut t = Terminal::new(TestBackend::new(110, 34)).unwrap();
        t.draw(|f| draw(f, m)).unwrap();
        let buf = t.backend().buffer().clone();
        let mut s = String::new();
        for y in 0..buf.area.height {
            for x in 0..buf.area.width {
                s.push_str(buf[(x, y)].symbol());
            }
            s.push('\n');
        }
        s
    }

    #[test]
    fn the_screen_shows_the_tick_the_faults_and_waiting() {
        let mut m = WatchModel::new("dom");
        assert!(screen(&m).contains("waiting for a plant on domain dom"));
        m.on_state(state(4321, 5), Instant::now());
        let s = screen(&m);
        assert!(s.contains("tick: 4321 of 20000"), "{s}");
        assert!(s.contains("rotor 1: delta = 0.400"), "{s}");
        assert!(s.contains("controller: l1"), "{s}");
    }
}

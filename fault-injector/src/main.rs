//! The `fault-injector` process: the presets (`quad_engine::scenario::preset`, the same as `bench`'s),
//! scenario files, and live faults and reference changes on a running simulation. Its command line is
//! `fault_injector::args::InjectorArgs`.

use fault_injector::args::{InjectorArgs, InjectorCommand};
use fault_injector::process::{run_schedule, set_fault, set_reference, status};
use std::time::Duration;

fn timeout(s: f64) -> anyhow::Result<Duration> {
    if s.is_finite() && s > 0.0 {
        Ok(Duration::from_secs_f64(s.min(1e6)))
    } else {
        anyhow::bail!("--timeout must be a positive number of seconds, got {s}")
    }
}

fn main() {
    let cli = quad_cli::parse_or_exit::<InjectorArgs>("fault-injector");
    if let Err(e) = dispatch(cli) {
        quad_cli::fail("fault-injector", &format!("{e:#}"));
    }
}

fn dispatch(cli: InjectorArgs) -> anyhow::Result<()> {
    let d = &cli.domain;
    let scenario = match cli.command {
        InjectorCommand::Preset(p) => p.scenario()?,
        InjectorCommand::Scenario { file } => quad_engine::scenario::file::load(&file)?,
        InjectorCommand::Set {
            rotor,
            delta,
            at_tick,
            timeout: t,
        } => {
            let r = quad_engine::check_rotor(rotor)?;
            let delta = quad_engine::check_delta(delta)?;
            println!("{}", set_fault(d, r, delta, at_tick, timeout(t)?)?);
            return Ok(());
        }
        InjectorCommand::Reference {
            x,
            y,
            z,
            psi,
            at_tick,
            timeout: t,
        } => {
            for (n, v) in [("x", x), ("y", y), ("z", z), ("psi", psi)] {
                if !v.is_finite() || v.abs() > 1e4 {
                    anyhow::bail!("--{n} must be a finite number within 1e4, got {v}");
                }
            }
            println!(
                "{}",
                set_reference(d, [x, y, z, psi], at_tick, timeout(t)?)?
            );
            return Ok(());
        }
        InjectorCommand::Status { timeout: t } => {
            println!("{}", status(d, timeout(t)?)?);
            return Ok(());
        }
    };
    scenario.check_within_run()?;
    Ok(run_schedule(d, &scenario)?)
}

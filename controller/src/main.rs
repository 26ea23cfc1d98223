//! The `controller` command: prints the design, runs the controller process, and asks a running
//! controller to switch algorithm. Its command line is `controller::args::ControllerArgs`.

use anyhow::Result;
use controller::args::{ControllerArgs, ControllerCommand, DesignArgs, SelectArgs};
use controller::select::select;
use quad_engine::Vehicle;
use quad_engine::control::design::Design;
use quad_wire::ipc::ASAP;
use std::time::Duration;

fn main() {
    let cli = quad_cli::parse_or_exit::<ControllerArgs>("controller");
    if let Err(e) = run(cli) {
        quad_cli::fail("controller", &format!("{e:#}"));
    }
}

fn run(cli: ControllerArgs) -> Result<()> {
    match cli.command {
        ControllerCommand::Design(DesignArgs { json, l1 }) => {
            let design =
                Design::with_params(&Vehicle::DRAGANFLY_X_PRO, Default::default(), l1.params())?;
            if json {
                println!("{}", serde_json::to_string_pretty(&design.to_json())?);
            } else {
                print_summary(&design);
            }
        }
        ControllerCommand::Run(a) => {
            controller::process::run(&a.config()?)?;
        }
        ControllerCommand::Select(SelectArgs {
            domain,
            algorithm,
            at_tick,
            timeout,
        }) => {
            if !(timeout.is_finite() && timeout > 0.0) {
                anyhow::bail!("--timeout must be a positive number of seconds, got {timeout}");
            }
            let answer = select(
                &domain,
                algorithm,
                at_tick.unwrap_or(ASAP),
                Duration::from_secs_f64(timeout.min(1e6)),
            )?;
            println!("{answer}");
        }
    }
    Ok(())
}

fn print_summary(d: &Design) {
    println!(
        "v_hover = {:.4} V (u_hover = {:.4} V^2)",
        d.vehicle.hover_voltage(),
        d.u_hover
    );
    println!("K1 (u1 = -K1 x, rows = rotors, columns = U V W P Q R X Y Z phi theta psi):");
    for i in 0..4 {
        let row: Vec<String> = (0..12).map(|j| format!("{:8.3}", d.k1[(i, j)])).collect();
        println!("  {}", row.join(" "));
    }
    println!("A - B K1 spectral abscissa = {:.4}", d.inner_loop_abscissa);
    println!(
        "Riccati relative residuals: K1 {:.2e}, LQR+I {:.2e}",
        d.k1_riccati_residual, d.lqri_riccati_residual
    );
}

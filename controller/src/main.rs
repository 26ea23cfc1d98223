//! The `controller` command: prints the design, and (issue 4) runs the controller process.

use anyhow::Result;
use clap::{Parser, Subcommand};
use controller::design::Design;
use quad_wire::Vehicle;

/// Controllers for the L1 fault-tolerant quadrotor (LQR, LQR+I, L1).
#[derive(Parser)]
#[command(
    version,
    about,
    after_help = "Example:\n  controller design --json | jq .K1"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compute every gain from the vehicle model and print it.
    #[command(after_help = "Example:\n  controller design --json")]
    Design {
        /// Print JSON (K1, Kg, Kp, Ki, v_hover, the L1 design, ...) instead of a summary.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        l1: controller::cli::L1Args,
    },
}

fn main() {
    let cli = quad_wire::cli::parse_or_exit::<Cli>("controller");
    if let Err(e) = run(cli) {
        quad_wire::cli::fail("controller", &format!("{e:#}"));
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Design { json, l1 } => {
            let design =
                Design::with_params(&Vehicle::DRAGANFLY_X_PRO, Default::default(), l1.params())?;
            if json {
                println!("{}", serde_json::to_string_pretty(&design.to_json())?);
            } else {
                print_summary(&design);
            }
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

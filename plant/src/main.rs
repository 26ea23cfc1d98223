//! The `plant` process: the simulated quadrotor and its 1 kHz clock (its command line is
//! `plant::args::PlantArgs`).

use plant::args::PlantArgs;
use plant::process::{report, run};

fn main() {
    let args = quad_cli::parse_or_exit::<PlantArgs>("plant");
    let cfg = args
        .config()
        .unwrap_or_else(|e| quad_cli::fail("plant", &e));
    match run(&cfg) {
        Ok(s) => println!("{}", report(&s)),
        Err(e) => quad_cli::fail("plant", &e),
    }
}

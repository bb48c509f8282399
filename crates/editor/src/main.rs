//! The `sinew` binary: command-line rendering now, the eframe editor later.

mod heatmap;
mod render_cmd;

use clap::{Parser, Subcommand};

/// sinew: sculpt, deform and render signed-distance-field shapes.
#[derive(Parser)]
#[command(name = "sinew", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (or the embedded default creature) to a PNG.
    Render(render_cmd::RenderArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render_cmd::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

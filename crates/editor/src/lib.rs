//! The `sinew` binary as a library: the eframe editor ([`app`]) and the command line, so
//! end-to-end tests can drive exactly what the binary runs.

pub mod app;
mod backend;
mod counted;
mod drawn;
mod export_cmd;
mod import_cmd;
mod outputs;
mod render_cmd;

use clap::{Parser, Subcommand};
use std::ffi::OsString;

/// sinew: sculpt, deform and render signed-distance-field shapes.
///
/// Without a subcommand, the editor opens on the embedded default creature.
#[derive(Parser)]
#[command(name = "sinew", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// Arguments of `sinew edit`.
#[derive(clap::Args)]
struct EditArgs {
    /// Scene file (RON) to open; without one, the embedded default creature.
    scene: Option<std::path::PathBuf>,
    /// Close the window once the viewport shows its first full-resolution image, printing what
    /// it drew (a scripted start and quit, for smoke tests under Xvfb).
    #[arg(long)]
    exit_after_render: bool,
    /// Which renderer draws the viewport: the GPU on a hardware adapter (auto), the GPU even on
    /// a software one (gpu), or the CPU worker (cpu). Default: $SINEW_VIEWPORT, else auto.
    #[arg(long, value_enum)]
    viewport: Option<app::ViewportChoice>,
}

#[derive(Subcommand)]
enum Command {
    /// Open the editor window on a scene file (or the embedded default creature).
    Edit(EditArgs),
    /// Render a scene (or the embedded default creature) to a PNG.
    Render(render_cmd::RenderArgs),
    /// Sweep every method over its parameters on the benchmark scenes against the ground truth;
    /// write tables, charts and image grids.
    Eval(sinew_eval::EvalArgs),
    /// Export the (posed) surface as a binary glTF mesh, or with --skinned the rest surface with
    /// its skeleton, weights and animations.
    ExportMesh(export_cmd::ExportArgs),
    /// Add a glTF file's skeleton and animation clips to a scene (merged by joint name into its
    /// skin, or as a new skin) and save the scene.
    ImportGltf(import_cmd::ImportArgs),
}

/// Runs the command line `args` (the first item is the program name).
///
/// Returns an error with a message a person can act on; `--help` and `--version` print and
/// return `Ok`.
pub fn run<I, T>(args: I) -> anyhow::Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            e.print()?;
            return Ok(());
        }
        Err(e) => {
            // clap's text starts with its own "error: "; the caller adds one.
            let text = e.render().to_string();
            let text = text.trim_end();
            return Err(anyhow::anyhow!(
                "{}",
                text.strip_prefix("error: ").unwrap_or(text)
            ));
        }
    };
    match cli.command {
        None => app::run(None, false, None),
        Some(Command::Edit(args)) => app::run(args.scene, args.exit_after_render, args.viewport),
        Some(Command::Render(args)) => render_cmd::run(&args),
        Some(Command::Eval(args)) => sinew_eval::run(&args),
        Some(Command::ExportMesh(args)) => export_cmd::run(&args),
        Some(Command::ImportGltf(args)) => import_cmd::run(&args),
    }
}

//! The `sinew` binary: see [`sinew_editor::run`].

fn main() -> std::process::ExitCode {
    match sinew_editor::run(std::env::args_os()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

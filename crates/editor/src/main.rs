//! The `sinew` binary: see [`sinew_editor::run`].

fn main() -> std::process::ExitCode {
    quiet_display_probe();
    match sinew_editor::run(std::env::args_os()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// Turns Mesa's device-select Vulkan layer off where there is no display session.
///
/// The layer connects to a Wayland or X server to learn which GPU drives the display and, without
/// `XDG_RUNTIME_DIR`, prints "error: XDG_RUNTIME_DIR is invalid or not set in the environment." on
/// every GPU render of a headless machine. sinew chooses its adapter itself (wgpu's power
/// preference), so the layer has nothing to add there; `NODEVICE_SELECT=1` is the layer's own
/// switch. A session that sets either variable keeps the layer as it is.
#[allow(unsafe_code)]
fn quiet_display_probe() {
    let set = |name: &str| std::env::var_os(name).is_some_and(|v| !v.is_empty());
    if !set("XDG_RUNTIME_DIR") && !set("NODEVICE_SELECT") {
        // SAFETY: the first statement of `main`, before any thread exists, so nothing can read
        // the environment while it changes.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}

//! An X server of its own for a test that opens real windows (scripts/test installs `xvfb`).

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running Xvfb on a display number of its own, so parallel test runs do not meet; killed
/// when dropped.
pub struct Xvfb {
    child: Child,
    /// The `DISPLAY` value, e.g. `:123`.
    pub display: String,
}

impl Xvfb {
    /// Starts Xvfb on display `100 + offset + pid % 800` and waits for its socket.
    pub fn start(offset: u32) -> Self {
        let number = 100 + offset + std::process::id() % 800;
        let display = format!(":{number}");
        let child = Command::new("Xvfb")
            .args([
                display.as_str(),
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb must be installed to run the window tests (scripts/test installs xvfb)");
        let socket = format!("/tmp/.X11-unix/X{number}");
        let started = Instant::now();
        while !Path::new(&socket).exists() {
            assert!(
                started.elapsed() < Duration::from_secs(20),
                "Xvfb did not open {display} within 20 s"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        Self { child, display }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

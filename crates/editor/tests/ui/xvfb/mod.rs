//! An X server of its own for a test that opens real windows (scripts/test installs `xvfb`).

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

/// A running Xvfb on a display number of its own, so parallel test runs do not meet; killed
/// when dropped.
pub struct Xvfb {
    child: Child,
    /// The `DISPLAY` value, e.g. `:123`.
    pub display: String,
}

impl Xvfb {
    /// Starts Xvfb on a free display and waits until it accepts connections: with `-displayfd`
    /// the server picks the display itself and writes its number to standard output once it is
    /// ready, so neither a stale socket of an earlier server nor one still starting up can be
    /// mistaken for it.
    pub fn start() -> Self {
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb must be installed to run the window tests (scripts/test installs xvfb)");
        let mut line = String::new();
        BufReader::new(
            child
                .stdout
                .take()
                .expect("Xvfb's standard output is piped"),
        )
        .read_line(&mut line)
        .expect("Xvfb's display number can be read");
        let number: u32 = line.trim().parse().unwrap_or_else(|_| {
            let status = child.try_wait().ok().flatten();
            panic!("Xvfb did not start (it wrote {line:?}; exit status {status:?})")
        });
        Self {
            child,
            display: format!(":{number}"),
        }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

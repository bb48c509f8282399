//! `sinew render`'s animation options: which clip, which time, which frames.

use anyhow::{Context, Result};
use sinew_core::rig::pose_scene;
use sinew_core::scene::Scene;

/// An inclusive range of frame numbers, `A..B` on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRange {
    /// First frame.
    pub first: u32,
    /// Last frame (included).
    pub last: u32,
}

impl FrameRange {
    /// Parses `A..B` (whole frame numbers, `A ≤ B`, both included).
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || {
            anyhow::anyhow!(
                "--frames expects A..B with whole frame numbers A ≤ B (both included), e.g. 0..47; found {text:?}"
            )
        };
        let (a, b) = text.trim().split_once("..").ok_or_else(bad)?;
        let first: u32 = a.trim().parse().map_err(|_| bad())?;
        let last: u32 = b.trim().parse().map_err(|_| bad())?;
        if first > last {
            return Err(bad());
        }
        Ok(Self { first, last })
    }

    /// The frames, in order.
    pub fn frames(&self) -> std::ops::RangeInclusive<u32> {
        self.first..=self.last
    }

    /// How many frames.
    pub fn len(&self) -> u64 {
        u64::from(self.last - self.first) + 1
    }
}

/// The file name of frame `frame` in a sequence whose last frame is `last`: `frame_0007.png`,
/// zero-padded to four digits or to the width of `last`.
pub fn frame_file_name(frame: u32, last: u32) -> String {
    let width = last.to_string().len().max(4);
    format!("frame_{frame:0width$}.png")
}

/// Poses `scene` (loaded from `file`) by `clip` at `time` seconds, with an error that names the
/// file and the option.
pub fn pose(scene: &mut Scene, file: &str, clip: Option<&str>, time: f32) -> Result<()> {
    pose_scene(scene, clip, time).with_context(|| format!("{file}: cannot pose the scene"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_inclusive_ranges_and_refuses_bad_ones() {
        assert_eq!(
            FrameRange::parse("0..2").unwrap(),
            FrameRange { first: 0, last: 2 }
        );
        assert_eq!(FrameRange::parse(" 5 .. 5").unwrap().len(), 1);
        for bad in [
            "", "3", "2..1", "a..b", "-1..3", "1...3", "1..2..3", "1.5..3",
        ] {
            let e = FrameRange::parse(bad).unwrap_err().to_string();
            assert!(e.contains("--frames expects A..B"), "{bad}: {e}");
        }
    }

    #[test]
    fn names_frames_with_zero_padding() {
        assert_eq!(frame_file_name(1, 2), "frame_0001.png");
        assert_eq!(frame_file_name(12, 99_999), "frame_00012.png");
    }
}

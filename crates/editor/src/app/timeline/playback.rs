//! Playback: a clock that follows the UI's time while playing and gives the frame to show, and a
//! count of the images the viewport drew in the last second, for the status bar.

use std::collections::VecDeque;

/// The time of the whole frame that `seconds` falls in, at `rate` frames per second.
pub fn snap_to_frame(seconds: f64, rate: f32) -> f32 {
    let rate = f64::from(rate);
    // A hair of slack, so a time computed as frame / rate lands on that frame.
    ((seconds * rate + 1e-6).floor().max(0.0) / rate) as f32
}

/// The time of the frame nearest `seconds`, at `rate` frames per second (where a scrub lands).
pub fn nearest_frame(seconds: f32, rate: f32) -> f32 {
    let frame = (f64::from(seconds) * f64::from(rate)).round().max(0.0);
    (frame / f64::from(rate)) as f32
}

/// The frame (rounded) that `time` seconds is at `rate` frames per second.
pub fn frame_of(time: f32, rate: f32) -> i64 {
    (f64::from(time) * f64::from(rate)).round() as i64
}

/// Whether the timeline plays, and how far it got.
#[derive(Debug, Clone)]
pub struct Playback {
    /// Whether time advances with the UI's clock.
    pub playing: bool,
    /// Whether playback starts over at the start of the clip after its end (else it stops there).
    pub looping: bool,
    /// The UI time (`egui::InputState::time`) of the last advance while playing.
    last: Option<f64>,
    /// Seconds into the clip, not snapped to frames.
    clock: f64,
    /// The UI times, within the last second, at which the viewport showed a new image.
    drawn: VecDeque<f64>,
    /// The shown image last seen: its request and downscale.
    seen: Option<(u64, u32)>,
    /// Whether the last image shown while playing was a preview (not full resolution).
    preview: bool,
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            playing: false,
            looping: true,
            last: None,
            clock: 0.0,
            drawn: VecDeque::new(),
            seen: None,
            preview: false,
        }
    }
}

impl Playback {
    /// Starts playing from `time`, or from the start when `time` is at or past `end`.
    pub fn play(&mut self, time: f32, end: f32) {
        self.playing = true;
        self.last = None;
        self.clock = if time >= end { 0.0 } else { f64::from(time) };
        self.drawn.clear();
    }

    /// Stops playing; the time stays where it is.
    pub fn pause(&mut self) {
        self.playing = false;
        self.last = None;
        self.drawn.clear();
    }

    /// Moves the clock to `time` (a scrub), playing on from there when playing.
    pub fn seek(&mut self, time: f32) {
        self.clock = f64::from(time);
    }

    /// While playing, advances the clock to the UI time `now` and returns the time to show:
    /// the start of the frame the clock is in (at `rate`). Past `end` it wraps to the start when
    /// looping, else it stops at `end`. `None` when not playing.
    pub fn advance(&mut self, now: f64, end: f32, rate: f32) -> Option<f32> {
        if !self.playing {
            return None;
        }
        let dt = self.last.map_or(0.0, |last| (now - last).max(0.0));
        self.last = Some(now);
        self.clock += dt;
        let end = f64::from(end);
        if self.clock >= end {
            if self.looping && end > 0.0 {
                self.clock = self.clock.rem_euclid(end);
            } else {
                self.clock = end;
                self.pause();
                return Some(end as f32);
            }
        }
        Some(snap_to_frame(self.clock, rate))
    }

    /// Counts the viewport's image (`shown`: its request and downscale) when it is new, at UI
    /// time `now`, while playing.
    pub fn observe(&mut self, now: f64, shown: Option<(u64, u32)>) {
        if shown != self.seen {
            self.seen = shown;
            if let (true, Some((_, downscale))) = (self.playing, shown) {
                self.drawn.push_back(now);
                self.preview = downscale > 1;
            }
        }
        while self.drawn.front().is_some_and(|&t| t <= now - 1.0) {
            self.drawn.pop_front();
        }
    }

    /// New images the viewport showed in the last second while playing.
    pub fn drawn_per_second(&self) -> usize {
        self.drawn.len()
    }

    /// The status bar's words while playing, e.g. "playing: previews only (3 fps drawn)".
    pub fn status(&self) -> Option<String> {
        if !self.playing {
            return None;
        }
        let n = self.drawn_per_second();
        Some(if self.preview {
            format!("playing: previews only ({n} fps drawn)")
        } else {
            format!("playing ({n} fps drawn)")
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_snap_to_the_frame_they_fall_in() {
        assert_eq!(snap_to_frame(0.0, 24.0), 0.0);
        assert_eq!(snap_to_frame(6.0 / 24.0, 24.0), 0.25);
        assert_eq!(snap_to_frame(0.26, 24.0), 0.25);
        assert_eq!(frame_of(0.25, 24.0), 6);
        assert_eq!(nearest_frame(0.49, 24.0), 0.5);
        assert_eq!(nearest_frame(-1.0, 24.0), 0.0);
        assert_eq!(frame_of(0.26, 30.0), 8);
    }

    #[test]
    fn playing_follows_the_clock_by_whole_frames_and_loops() {
        let mut p = Playback::default();
        assert_eq!(p.advance(5.0, 1.0, 24.0), None, "paused");
        p.play(0.0, 1.0);
        // The first advance only starts the clock.
        assert_eq!(p.advance(10.0, 1.0, 24.0), Some(0.0));
        assert_eq!(p.advance(10.1, 1.0, 24.0), Some(2.0 / 24.0));
        assert_eq!(p.advance(10.9, 1.0, 24.0), Some(0.875));
        // 1.1 s in: past the end, so 0.1 s into the next loop.
        assert_eq!(p.advance(11.1, 1.0, 24.0), Some(2.0 / 24.0));
        assert!(p.playing);
    }

    #[test]
    fn without_loop_playback_stops_at_the_end_and_starts_over_next_time() {
        let mut p = Playback {
            looping: false,
            ..Playback::default()
        };
        p.play(0.5, 1.0);
        p.advance(0.0, 1.0, 24.0);
        assert_eq!(p.advance(0.75, 1.0, 24.0), Some(1.0));
        assert!(!p.playing);
        p.play(1.0, 1.0);
        assert_eq!(p.advance(3.0, 1.0, 24.0), Some(0.0), "from the start");
    }

    #[test]
    fn the_status_counts_images_of_the_last_second() {
        let mut p = Playback::default();
        p.observe(0.0, Some((1, 8)));
        assert_eq!(p.status(), None);
        p.play(0.0, 1.0);
        for (i, now) in [0.1, 0.4, 0.7, 1.0].into_iter().enumerate() {
            p.observe(now, Some((i as u64 + 2, 8)));
        }
        // The same image again is not a new one.
        p.observe(1.05, Some((5, 8)));
        assert_eq!(p.drawn_per_second(), 4);
        p.observe(1.2, Some((5, 8)));
        assert_eq!(
            p.drawn_per_second(),
            3,
            "the image at 0.1 s is over a second old"
        );
        assert_eq!(
            p.status().as_deref(),
            Some("playing: previews only (3 fps drawn)")
        );
        p.observe(1.3, Some((5, 1)));
        assert_eq!(p.status().as_deref(), Some("playing (4 fps drawn)"));
    }
}

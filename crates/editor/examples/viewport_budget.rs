//! Issue 13's budgets, measured on the real app: the editor's `ui` driven frame by frame through
//! kittest (no window, no vsync: frames are paced at 60 Hz here), on the default creature with
//! an 800×600 viewport (panels hidden).
//!
//! - **Edit latency**: a slider-drag step (the body's blend grows 0.01, as a drag of the blend
//!   field sends it) is made, then frames run until the viewport shows an image of the edited
//!   scene; the figure is the time from the edit to the end of that frame. Medians of 12 edits,
//!   each waited out to full resolution (the first, which compiles from scratch, not counted).
//! - **UI frame time while refining**: the wall time of every frame (`ui` plus kittest's own
//!   accessibility pass) between an edit and its full-resolution image.
//! - **Continuous drag**: an edit every frame for 3 s; frame times and how many new images a
//!   second reach the screen.
//!
//! `cargo run --release -p sinew-editor --example viewport_budget` (CPU worker; figures in
//! docs/editor.md). With `-- --gpu`, the GPU viewport forced on kittest's wgpu device (lavapipe
//! here): each frame is also rendered, which is where the paint callback records.

use egui_kittest::Harness;
use sinew_core::scene::Scene;
use sinew_editor::app::{Persisted, Project, SinewApp, ViewportChoice};
use std::time::{Duration, Instant};

/// The frame period the loop paces to (a 60 Hz display).
const PERIOD: Duration = Duration::from_micros(16_667);

struct Bench {
    h: Harness<'static, SinewApp>,
    gpu: bool,
    frame_times: Vec<Duration>,
}

impl Bench {
    fn new(gpu: bool, height: f32) -> Self {
        let mut persisted = Persisted::default();
        persisted.panels.outliner = false;
        persisted.panels.properties = false;
        let project = Project::new(Scene::default_scene());
        let choice = if gpu {
            ViewportChoice::Gpu
        } else {
            ViewportChoice::Cpu
        };
        let mut builder = Harness::builder().with_size([800.0, height]);
        if gpu {
            builder = builder.wgpu();
        }
        let h =
            builder.build_eframe(move |cc| SinewApp::with_backend(cc, project, persisted, choice));
        Self {
            h,
            gpu,
            frame_times: Vec::new(),
        }
    }

    /// One UI frame (rendered too for the GPU viewport), paced to the display period; its
    /// work time is recorded.
    fn frame(&mut self) {
        let start = Instant::now();
        self.h.step();
        if self.gpu {
            self.h.render().expect("kittest renders on wgpu");
        }
        let spent = start.elapsed();
        self.frame_times.push(spent);
        std::thread::sleep(PERIOD.saturating_sub(spent));
    }

    fn shown(&self) -> Option<(u64, u32, [usize; 2])> {
        self.h
            .state()
            .viewport_shown()
            .map(|s| (s.request, s.downscale, s.size))
    }

    fn refined(&mut self) -> bool {
        self.h.state_mut().wait_for_full_render(Duration::ZERO)
    }

    /// Frames until the full-resolution image of the newest request is shown.
    fn until_refined(&mut self, limit: Duration) {
        let start = Instant::now();
        while !self.refined() {
            assert!(start.elapsed() < limit, "not refined within {limit:?}");
            self.frame();
        }
    }

    fn edit(&mut self, blend: f32) {
        self.h.state_mut().project_mut().scene.brushes[1].blend = blend;
    }
}

fn median(v: &mut [Duration]) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn percentile(v: &mut [Duration], p: f64) -> Duration {
    v.sort();
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn ms(d: Duration) -> String {
    format!("{:.1} ms", d.as_secs_f64() * 1e3)
}

fn main() {
    let gpu = std::env::args().any(|a| a == "--gpu");
    let limit = Duration::from_secs(if gpu { 600 } else { 120 });
    // Find the window height that gives a 600-pixel-high viewport.
    let mut b = Bench::new(gpu, 660.0);
    b.until_refined(limit);
    let [w, h] = b.shown().expect("a frame is shown").2;
    if h != 600 {
        b = Bench::new(gpu, 660.0 + 600.0 - h as f32);
        b.until_refined(limit);
    }
    let size = b.shown().unwrap().2;
    println!(
        "viewport {}x{} ({}), {} threads",
        size[0],
        size[1],
        if gpu { "GPU viewport" } else { "CPU worker" },
        std::thread::available_parallelism().map_or(1, usize::from)
    );
    assert_eq!((w, size[1]), (800, 600), "an 800x600 viewport");

    let (mut first, mut full, mut refining) = (Vec::new(), Vec::new(), Vec::new());
    let base = b.h.state().project().scene.brushes[1].blend;
    for step in 0..13 {
        let before = b.shown().map_or(0, |s| s.0);
        b.edit(base + 0.01 * (step + 1) as f32);
        b.frame_times.clear();
        let start = Instant::now();
        let mut first_at = None;
        while !(first_at.is_some() && b.refined()) {
            b.frame();
            if first_at.is_none() && b.shown().is_some_and(|s| s.0 > before) {
                first_at = Some(start.elapsed());
            }
            assert!(start.elapsed() < limit, "not refined within {limit:?}");
        }
        if step > 0 {
            first.push(first_at.unwrap());
            full.push(start.elapsed());
            refining.append(&mut b.frame_times);
        }
    }
    let frames = refining.len();
    let refine_time: Duration = full.iter().sum();
    println!(
        "edit to first updated image: median {} (of {}), max {}",
        ms(median(&mut first)),
        first.len(),
        ms(*first.iter().max().unwrap())
    );
    println!("edit to full resolution: median {}", ms(median(&mut full)));
    println!(
        "UI while refining: {:.0} frames/s ({frames} frames), frame time median {}, p95 {}, \
         max {}",
        frames as f64 / refine_time.as_secs_f64(),
        ms(median(&mut refining)),
        ms(percentile(&mut refining, 0.95)),
        ms(*refining.iter().max().unwrap())
    );

    // A continuous drag: one edit per frame for three seconds.
    b.frame_times.clear();
    let start = Instant::now();
    let mut seen = Vec::new();
    let mut step = 0;
    while start.elapsed() < Duration::from_secs(3) {
        step += 1;
        b.edit(base + 0.2 + 0.001 * step as f32);
        b.frame();
        if let Some(s) = b.shown()
            && seen.last() != Some(&s.0)
        {
            seen.push(s.0);
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    let mut drag = std::mem::take(&mut b.frame_times);
    println!(
        "continuous drag ({} frames in {elapsed:.1} s, {:.0} frames/s): frame time median {}, \
         p95 {}, max {}; {:.1} new images/s shown",
        drag.len(),
        drag.len() as f64 / elapsed,
        ms(median(&mut drag)),
        ms(percentile(&mut drag, 0.95)),
        ms(*drag.iter().max().unwrap()),
        seen.len() as f64 / elapsed
    );
}

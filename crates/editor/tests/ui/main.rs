//! The editor through its real UI, in one test binary: kittest drives the app (menus, panels,
//! the viewport, gizmos, files, snapshots), and the window tests start the real `sinew` binary
//! under Xvfb. One binary rather than eight because each links egui, eframe and wgpu, which
//! costs this 2-core machine most of a minute per binary in `scripts/test`.
//!
//! Snapshots and windows render on wgpu: run through `scripts/test` (or with lavapipe and Xvfb
//! set up as it does).

mod common;
mod xvfb;

mod axis_handles_ui;
mod deformer_panel_ui;
mod editor_ui;
mod ffd_ui;
mod files_ui;
mod fold_ui;
mod gpu_viewport_ui;
mod groups_ui;
mod import_skeleton_ui;
mod kelvinlet_ui;
mod overlays_ui;
mod recovery_window;
mod rig_ui;
mod timeline_ui;
mod toolbar_ui;
mod transform_ui;
mod weights_ui;
mod window;

//! Renders the small pictures of `docs/deformers.md`: one deformed asset scene per deformer kind,
//! drawn by non-linear sphere tracing. Run from the repository root:
//! `cargo run --release -p sinew-eval --example deformer_pictures`.

use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let out = Path::new("docs/images/deformers");
    std::fs::create_dir_all(out)?;
    for (name, picture) in [
        ("twisted-bar", "twist"),
        ("bent-bar", "bend"),
        ("creature-grab", "kelvinlet"),
        ("creature-ffd", "ffd"),
        ("arm-skin", "skin"),
    ] {
        let mut scene = Scene::load(&Path::new("assets/deformed").join(format!("{name}.ron")))?;
        scene.render.width = 192;
        scene.render.height = 192;
        let weights = sinew_eval::weights_for(name);
        let method = Method::Nlst(NlstSettings::default());
        let r = render_scene(&scene, method, &CurveOptions::default(), &weights, &|_| {})?;
        let path = out.join(format!("{picture}.png"));
        image::save_buffer(
            &path,
            &r.render.to_srgb8(),
            192,
            192,
            image::ExtendedColorType::Rgb8,
        )?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

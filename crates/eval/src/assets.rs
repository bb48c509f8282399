//! The repository's asset scenes (`assets/deformed`, `assets/scenes` and `assets/stress`), built
//! into the library with `include_str!`: `sinew eval` and [`weights_for`](crate::weights_for)
//! find them from any folder, with no path of the build machine baked into the binary.

use sinew_core::scene::{Scene, SceneError};

/// One asset scene built into the library.
#[derive(Debug, Clone, Copy)]
pub struct Asset {
    /// Its folder under `assets/`: `deformed`, `scenes` or `stress`.
    pub folder: &'static str,
    /// Its file name without `.ron`.
    pub name: &'static str,
    /// The scene's RON text.
    pub ron: &'static str,
}

impl Asset {
    /// The asset's path in the repository, `assets/FOLDER/NAME.ron`, as errors name it.
    pub fn path(&self) -> String {
        format!("assets/{}/{}.ron", self.folder, self.name)
    }

    /// Parses and validates the scene.
    pub fn scene(&self) -> Result<Scene, SceneError> {
        Scene::from_ron(self.ron, &self.path())
    }
}

macro_rules! asset {
    ($folder:literal, $name:literal) => {
        Asset {
            folder: $folder,
            name: $name,
            ron: include_str!(concat!("../../../assets/", $folder, "/", $name, ".ron")),
        }
    };
}

/// Every asset scene, folder by folder in the order [`find`] looks names up: `deformed`, then
/// `scenes`, then `stress`.
pub const ASSETS: &[Asset] = &[
    asset!("deformed", "arm-skin"),
    asset!("deformed", "bent-bar"),
    asset!("deformed", "creature-ffd"),
    asset!("deformed", "creature-grab"),
    asset!("deformed", "creature-tail-to-head"),
    asset!("deformed", "twisted-bar"),
    asset!("scenes", "arm"),
    asset!("scenes", "bar"),
    asset!("scenes", "comb"),
    asset!("scenes", "creature"),
    asset!("stress", "comb"),
    asset!("stress", "cup"),
    asset!("stress", "ffd-fold"),
    asset!("stress", "ffd-shear"),
    asset!("stress", "grazing"),
    asset!("stress", "huge-scale"),
    asset!("stress", "kelvinlet-fold"),
    asset!("stress", "near-singular"),
    asset!("stress", "outside-bounds"),
    asset!("stress", "scale-1"),
    asset!("stress", "scale-fold"),
    asset!("stress", "tail-touches-head"),
    asset!("stress", "tiny-scale"),
    asset!("stress", "twist-1080"),
    asset!("stress", "twist-720"),
];

/// The asset scene called `name` (`arm-skin`, `creature`, …), from the first folder that holds
/// one in the order of [`ASSETS`].
pub fn find(name: &str) -> Option<&'static Asset> {
    ASSETS.iter().find(|a| a.name == name)
}

/// The asset scene called `name` in `assets/FOLDER`.
pub fn find_in(folder: &str, name: &str) -> Option<&'static Asset> {
    ASSETS.iter().find(|a| a.folder == folder && a.name == name)
}

/// The names of the asset scenes in `assets/FOLDER`.
pub fn names_in(folder: &str) -> impl Iterator<Item = &'static str> {
    ASSETS
        .iter()
        .filter(move |a| a.folder == folder)
        .map(|a| a.name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The built-in table names exactly the RON files in `assets/` (a new asset must be added to
    /// it), and every one parses.
    #[test]
    fn the_table_is_the_assets_folder() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
        let mut on_disk = Vec::new();
        for folder in ["deformed", "scenes", "stress"] {
            for entry in std::fs::read_dir(root.join(folder)).unwrap() {
                let path = entry.unwrap().path();
                if path.extension().is_some_and(|e| e == "ron") {
                    let name = path.file_stem().unwrap().to_string_lossy();
                    on_disk.push(format!("{folder}/{name}"));
                }
            }
        }
        on_disk.sort();
        let mut built_in: Vec<String> = ASSETS
            .iter()
            .map(|a| format!("{}/{}", a.folder, a.name))
            .collect();
        built_in.sort();
        assert_eq!(built_in, on_disk);
        for asset in ASSETS {
            asset.scene().unwrap_or_else(|e| panic!("{e}"));
        }
    }

    #[test]
    fn names_are_looked_up_deformed_then_scenes_then_stress() {
        assert_eq!(find("arm-skin").unwrap().folder, "deformed");
        assert_eq!(find("comb").unwrap().folder, "scenes");
        assert_eq!(find_in("stress", "comb").unwrap().folder, "stress");
        assert!(find("no-such-scene").is_none());
    }
}

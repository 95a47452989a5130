//! The viewer's settings, kept between runs as JSON in `$VITREOUS_VIEWER_SETTINGS`, else
//! `$XDG_CONFIG_HOME/vitreous/viewer.json`, else `~/.config/vitreous/viewer.json`.
use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize};
use vitreous_core::FresnelModel;
use vitreous_render::gpu::render::Mode;

/// The Fresnel model, as saved (`"exact"`, `"schlick"`, `"off"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fresnel {
    /// Exact Fresnel weights.
    #[default]
    Exact,
    /// Schlick's approximation.
    Schlick,
    /// No Fresnel weighting.
    Off,
}

impl Fresnel {
    /// Every choice, in the menu's order.
    pub const ALL: [Fresnel; 3] = [Fresnel::Exact, Fresnel::Schlick, Fresnel::Off];

    /// Its name in the menu and the file.
    pub fn name(self) -> &'static str {
        match self {
            Fresnel::Exact => "exact",
            Fresnel::Schlick => "schlick",
            Fresnel::Off => "off",
        }
    }

    /// The core's model.
    pub fn model(self) -> FresnelModel {
        match self {
            Fresnel::Exact => FresnelModel::Exact,
            Fresnel::Schlick => FresnelModel::Schlick,
            Fresnel::Off => FresnelModel::Off,
        }
    }
}

/// Where the virtual vertices are solved, as saved (`"compute"`, `"vertex"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Solve {
    /// In a compute pass before the layers.
    #[default]
    Compute,
    /// In the vertex shader of each layer.
    Vertex,
}

impl Solve {
    /// The renderer's mode.
    pub fn mode(self) -> Mode {
        match self {
            Solve::Compute => Mode::Compute,
            Solve::Vertex => Mode::Vertex,
        }
    }
}

/// A field's saved value, or its default where the file holds something it cannot be (an unknown
/// name, a value of another type): one bad field does not cost the others.
fn or_default<'de, D: Deserializer<'de>, T: serde::de::DeserializeOwned + Default>(
    d: D,
) -> Result<T, D::Error> {
    let value = serde_json::Value::deserialize(d)?;
    Ok(serde_json::from_value(value).unwrap_or_default())
}

/// What the user chose, as saved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// A built-in scene's name, or a `.gltf` / `.glb` path.
    pub scene: String,
    /// The Fresnel model.
    #[serde(deserialize_with = "or_default")]
    pub fresnel: Fresnel,
    /// The largest number of events, 1 to 8.
    pub max_events: usize,
    /// The tessellation tolerance, pixels.
    pub tolerance: f64,
    /// Where the virtual vertices are solved.
    #[serde(deserialize_with = "or_default")]
    pub mode: Solve,
    /// Samples per pixel along each axis, 1 to 4.
    pub supersample: u32,
    /// How much of the class map is mixed into the image, 0 to 1.
    pub overlay: f32,
    /// The render's size is the view's size divided by this (1: full resolution).
    pub resolution_divisor: u32,
    /// Show the side panel.
    pub side_panel: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            scene: vitreous_render::assets::DEFAULT_SCENE.into(),
            fresnel: Fresnel::Exact,
            max_events: 8,
            tolerance: 0.5,
            mode: Solve::Compute,
            supersample: 2,
            overlay: 0.0,
            resolution_divisor: 1,
            side_panel: true,
        }
    }
}

impl Settings {
    /// Where the settings live.
    pub fn path() -> Option<PathBuf> {
        if let Some(p) = std::env::var_os("VITREOUS_VIEWER_SETTINGS") {
            return Some(PathBuf::from(p));
        }
        let config = std::env::var_os("XDG_CONFIG_HOME")
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
        Some(config.join("vitreous").join("viewer.json"))
    }

    /// The saved settings; the defaults where there are none, and for fields a file lacks or
    /// cannot use. A file that is not valid JSON is reported and ignored.
    pub fn load(path: &Path) -> (Self, Option<String>) {
        let Ok(text) = std::fs::read_to_string(path) else {
            return (Self::default(), None);
        };
        match serde_json::from_str::<Settings>(&text) {
            Ok(s) => (s.sanitized(), None),
            Err(e) => (
                Self::default(),
                Some(format!("{}: ignored ({e})", path.display())),
            ),
        }
    }

    /// Writes the settings, creating the folder.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        std::fs::write(path, text)
    }

    /// The settings with every value brought into its range.
    pub fn sanitized(mut self) -> Self {
        let d = Self::default();
        self.max_events = self.max_events.clamp(1, 8);
        if !(self.tolerance.is_finite() && self.tolerance >= 0.05) {
            self.tolerance = d.tolerance;
        }
        self.tolerance = self.tolerance.min(16.0);
        self.supersample = self.supersample.clamp(1, 4);
        if !self.overlay.is_finite() {
            self.overlay = 0.0;
        }
        self.overlay = self.overlay.clamp(0.0, 1.0);
        self.resolution_divisor = self.resolution_divisor.clamp(1, 8);
        if self.scene.is_empty() {
            self.scene = d.scene;
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("vitreous-viewer-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir.join("sub").join("viewer.json")
    }

    #[test]
    fn settings_survive_a_save_and_a_load() {
        let path = tmp("round-trip");
        let s = Settings {
            scene: "water-tank".into(),
            fresnel: Fresnel::Schlick,
            max_events: 3,
            tolerance: 2.0,
            mode: Solve::Vertex,
            supersample: 1,
            overlay: 0.25,
            resolution_divisor: 2,
            side_panel: false,
        };
        s.save(&path).unwrap();
        let (back, warning) = Settings::load(&path);
        assert_eq!(back, s);
        assert!(warning.is_none());
    }

    #[test]
    fn bad_or_missing_settings_fall_back_to_the_defaults() {
        let path = tmp("bad");
        assert_eq!(Settings::load(&path).0, Settings::default());
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, "{ not json").unwrap();
        let (s, warning) = Settings::load(&path);
        assert_eq!(s, Settings::default());
        assert!(warning.unwrap().contains("ignored"));
        // Out-of-range values are brought back; missing fields take their defaults.
        std::fs::write(
            &path,
            r#"{"max_events": 99, "tolerance": -1, "fresnel": "sometimes", "mode": 3, "overlay": 7, "supersample": 2}"#,
        )
        .unwrap();
        let (s, _) = Settings::load(&path);
        assert_eq!(s.max_events, 8);
        assert_eq!(s.tolerance, 0.5);
        assert_eq!(s.fresnel, Fresnel::Exact);
        assert_eq!(s.overlay, 1.0);
        assert_eq!(s.mode, Solve::Compute);
        assert_eq!(s.scene, Settings::default().scene);
        // The names in the file are the menu's.
        let text = serde_json::to_string(&Settings {
            fresnel: Fresnel::Off,
            mode: Solve::Vertex,
            ..Settings::default()
        })
        .unwrap();
        assert!(
            text.contains(r#""fresnel":"off""#) && text.contains(r#""mode":"vertex""#),
            "{text}"
        );
    }
}

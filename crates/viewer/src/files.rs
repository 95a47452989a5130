//! File > Open: a small browser of folders and `.gltf` / `.glb` files.
use std::path::{Path, PathBuf};

use crate::error::ViewerError;

/// An entry of a folder listing.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Entry {
    /// A sub-folder.
    Folder(String),
    /// A scene file.
    Scene(String),
}

/// `true` for the files the viewer opens.
pub fn is_scene(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// The folders and scene files of `dir` (hidden ones left out), folders first, by name.
pub fn list(dir: &Path) -> std::io::Result<Vec<Entry>> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        let path = e.path();
        if path.is_dir() {
            out.push(Entry::Folder(name));
        } else if is_scene(&path) {
            out.push(Entry::Scene(name));
        }
    }
    out.sort();
    Ok(out)
}

/// The browser's state.
pub struct Browser {
    /// The folder shown.
    pub dir: PathBuf,
    /// Its entries, or why they could not be read.
    pub entries: Result<Vec<Entry>, ViewerError>,
    /// A path typed by the user.
    pub typed: String,
}

impl Browser {
    /// A browser at `dir`.
    pub fn new(dir: PathBuf) -> Self {
        let entries = list(&dir).map_err(ViewerError::io(&dir));
        let typed = dir.display().to_string();
        Self { dir, entries, typed }
    }

    /// Shows the browser; returns a scene file the user picked.
    pub fn ui(&mut self, ui: &mut egui::Ui) -> Option<PathBuf> {
        let mut go: Option<PathBuf> = None;
        let mut picked = None;
        ui.horizontal(|ui| {
            if ui.button("Up").clicked() {
                go = self.dir.parent().map(Path::to_path_buf);
            }
            let edit = ui.text_edit_singleline(&mut self.typed);
            if edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                let p = PathBuf::from(self.typed.trim());
                if p.is_dir() {
                    go = Some(p);
                } else {
                    picked = Some(p);
                }
            }
        });
        ui.separator();
        egui::ScrollArea::vertical()
            .max_height(320.0)
            .show(ui, |ui| match &self.entries {
                Err(e) => {
                    ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
                }
                Ok(entries) if entries.is_empty() => {
                    ui.weak("no folders or .gltf / .glb files here");
                }
                Ok(entries) => {
                    for e in entries {
                        match e {
                            Entry::Folder(n) => {
                                if ui.selectable_label(false, format!("[{n}]")).clicked() {
                                    go = Some(self.dir.join(n));
                                }
                            }
                            Entry::Scene(n) => {
                                if ui.selectable_label(false, n).clicked() {
                                    picked = Some(self.dir.join(n));
                                }
                            }
                        }
                    }
                }
            });
        if let Some(d) = go {
            *self = Self::new(d);
        }
        picked
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_listing_shows_folders_and_scenes_only() {
        let dir = std::env::temp_dir().join(format!("vitreous-files-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::create_dir_all(dir.join(".hidden")).unwrap();
        for f in ["a.gltf", "B.GLB", "notes.txt", "c.png"] {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        let l = list(&dir).unwrap();
        assert_eq!(
            l,
            vec![
                Entry::Folder("sub".into()),
                Entry::Scene("B.GLB".into()),
                Entry::Scene("a.gltf".into())
            ]
        );
        assert!(list(&dir.join("missing")).is_err());
    }
}

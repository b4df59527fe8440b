//! Scene-wide settings read from `extras`: where they are looked up (the scene's, the file's top
//! level, for some the `asset`'s), the image size, and the environment (`color`, or an EXR `map`
//! with a `strength`; `--environment` replaces it). A black constant environment is no light and
//! is left out.

use std::path::Path;

use glam::Vec3;

use super::buffers::relative_path;
use super::{named, Importer};
use crate::scene::overrides::read_environment_map;
use crate::scene::{Environment, SceneError};

/// Largest accepted image side from the scene's extras.
const MAX_IMAGE_SIDE: u64 = 16384;

impl Importer<'_> {
    /// The parsed `extras` that scene-wide settings are looked up in, in order, each with its
    /// element name: the scene's, the file's top level and (with `asset`) the `asset`'s.
    pub(super) fn scene_extras(
        &self,
        scene: &gltf::Scene,
        asset: bool,
    ) -> Result<Vec<(String, serde_json::Value)>, SceneError> {
        let root = self.document.as_json();
        let scene_extras = format!("{}.extras", named("scenes", scene.index(), None));
        let mut candidates = vec![
            (scene_extras, scene.extras()),
            ("extras".into(), &root.extras),
        ];
        if asset {
            candidates.push(("asset.extras".into(), &root.asset.extras));
        }
        let mut values = Vec::new();
        for (element, extras) in candidates {
            let Some(raw) = extras else { continue };
            let value: serde_json::Value = serde_json::from_str(raw.get())
                .map_err(|e| self.err(&element, format!("cannot parse: {e}")))?;
            values.push((element, value));
        }
        Ok(values)
    }

    /// `{"width": W, "height": H}` from the scene's extras, else the top-level or `asset` extras.
    pub(super) fn image_size(&self, scene: &gltf::Scene) -> Result<Option<(u32, u32)>, SceneError> {
        for (element, value) in self.scene_extras(scene, true)? {
            let element = element.as_str();
            let side = |key: &str, v: &serde_json::Value| {
                v.as_u64()
                    .filter(|s| (1..=MAX_IMAGE_SIDE).contains(s))
                    .map(|s| s as u32)
                    .ok_or_else(|| {
                        self.err(
                            element,
                            format!("{key} must be an integer in 1..={MAX_IMAGE_SIDE}, not {v}"),
                        )
                    })
            };
            match (value.get("width"), value.get("height")) {
                (None, None) => continue,
                (Some(w), Some(h)) => return Ok(Some((side("width", w)?, side("height", h)?))),
                _ => return Err(self.err(element, "needs both width and height")),
            }
        }
        Ok(None)
    }

    /// The environment: `--environment` when given (its description and map go into the content
    /// hash), else the one in the scene's extras.
    pub(super) fn scene_environment(
        &self,
        scene: &gltf::Scene,
    ) -> Result<Option<Environment>, SceneError> {
        let Some(sky) = &self.options.environment else {
            return self.environment(scene);
        };
        let (environment, map_bytes) = sky
            .environment()
            .map_err(|m| self.err("--environment", m))?;
        let described = format!("--environment {:?} x {}", sky.value, sky.strength);
        self.content.add(described.as_bytes());
        self.content.add(&map_bytes);
        Ok(environment)
    }

    /// `{"environment": {"color": [r, g, b]}}` (radiance, cd/m^2) from the scene's extras, else
    /// the top-level extras. A black environment is no light and is left out.
    fn environment(&self, scene: &gltf::Scene) -> Result<Option<Environment>, SceneError> {
        for (element, value) in self.scene_extras(scene, false)? {
            let Some(environment) = value.get("environment") else {
                continue;
            };
            let element = format!("{element}.environment");
            let Some(fields) = environment.as_object() else {
                return Err(self.err(element, format!("must be an object, not {environment}")));
            };
            if let Some(key) = fields
                .keys()
                .find(|k| !["color", "map", "strength"].contains(&k.as_str()))
            {
                return Err(self.err(
                    element,
                    format!(
                        "unknown key {key:?} (expected \"color\", or \"map\" and \"strength\")"
                    ),
                ));
            }
            if let Some(map) = fields.get("map") {
                if fields.contains_key("color") {
                    return Err(self.err(element, "give either \"color\" or \"map\", not both"));
                }
                return self
                    .environment_map(&element, map, fields.get("strength"))
                    .map(Some);
            }
            if fields.contains_key("strength") {
                return Err(self.err(element, "\"strength\" applies only to a \"map\""));
            }
            let Some(color) = fields.get("color") else {
                return Err(self.err(
                    element,
                    "needs \"color\": [r, g, b] or \"map\": \"file.exr\"",
                ));
            };
            let element = format!("{element}.color");
            let channels: Option<Vec<f32>> =
                color.as_array().filter(|a| a.len() == 3).and_then(|a| {
                    a.iter()
                        .map(|v| v.as_f64().map(|v| v as f32))
                        .collect::<Option<Vec<f32>>>()
                });
            let radiance = match channels {
                Some(c) if c.iter().all(|v| v.is_finite() && *v >= 0.0) => {
                    Vec3::new(c[0], c[1], c[2])
                }
                _ => {
                    return Err(self.err(
                        element,
                        format!(
                        "must be three non-negative finite numbers (radiance, cd/m^2), not {color}"
                    ),
                    ))
                }
            };
            return Ok((radiance.max_element() > 0.0).then_some(Environment {
                radiance,
                map: None,
            }));
        }
        Ok(None)
    }

    /// `"map": "file.exr"` (relative to the scene's folder, inside it) and `"strength"` (a
    /// non-negative finite number, default 1) of the environment extras at `element`.
    fn environment_map(
        &self,
        element: &str,
        map: &serde_json::Value,
        strength: Option<&serde_json::Value>,
    ) -> Result<Environment, SceneError> {
        let strength = match strength {
            None => 1.0,
            Some(v) => v
                .as_f64()
                .map(|s| s as f32)
                .filter(|s| s.is_finite() && *s >= 0.0)
                .ok_or_else(|| {
                    self.err(
                        format!("{element}.strength"),
                        format!("must be a non-negative finite number, not {v}"),
                    )
                })?,
        };
        let map_element = format!("{element}.map");
        let uri = map.as_str().ok_or_else(|| {
            self.err(
                &map_element,
                format!("must be a file name (string), not {map}"),
            )
        })?;
        let relative = relative_path(uri).map_err(|m| self.err(&map_element, m))?;
        let path = self.file.parent().unwrap_or(Path::new(".")).join(relative);
        let (map, bytes) = read_environment_map(&path).map_err(|m| self.err(&map_element, m))?;
        self.content.add(&bytes);
        Ok(Environment {
            radiance: Vec3::splat(strength),
            map: Some(map),
        })
    }
}

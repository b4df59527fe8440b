//! Cameras: which camera renders (`--camera` by camera or node name or `cameras[i]` index, else the
//! first perspective camera in traversal order, else none and the automatic one), its perspective
//! projection checked (orthographic cameras are rejected), its frame made rigid, the thin lens
//! from its node's extras and the shutter from the scene's extras.

use gltf::json;

use super::nodes::{rigid, PlacedNode};
use super::{named, Importer};
use crate::scene::{Camera, SceneError, ThinLens};

/// A camera on a placed node: the node, its index in `cameras`, and its JSON.
type PlacedCamera<'p, 'd> = (&'p PlacedNode<'d>, usize, &'p json::camera::Camera);

impl Importer<'_> {
    /// The camera named `camera_name` (a camera or node name, else a `cameras[i]` index), else
    /// the first perspective camera, and the index of its node in `placed`; None for the
    /// automatic camera (`camera_name` "auto", or no camera in the scene and none asked for).
    pub(super) fn camera(
        &self,
        placed: &[PlacedNode],
        camera_name: Option<&str>,
        scene_element: &str,
    ) -> Result<Option<(Camera, usize)>, SceneError> {
        if camera_name == Some("auto") {
            return Ok(None);
        }
        let root = self.document.as_json();
        let cameras: Vec<PlacedCamera> = placed
            .iter()
            .filter_map(|p| {
                let index = p.node.camera()?.index();
                Some((p, index, root.cameras.get(index)?))
            })
            .collect();
        if camera_name.is_none() && cameras.is_empty() {
            return Ok(None);
        }
        let chosen = match camera_name {
            Some(name) => cameras
                .iter()
                .find(|(p, _, camera)| {
                    camera.name.as_deref() == Some(name) || p.node.name() == Some(name)
                })
                .or_else(|| {
                    let index: usize = name.parse().ok()?;
                    cameras.iter().find(|(_, i, _)| *i == index)
                }),
            None => cameras.iter().find(|(_, _, camera)| is_perspective(camera)),
        };
        let Some(chosen) = chosen else {
            return Err(self.no_such_camera(&cameras, camera_name, scene_element));
        };
        self.perspective_camera(placed, chosen).map(Some)
    }

    /// The error when no camera of `cameras` is `camera_name` (or, for None, perspective).
    fn no_such_camera(
        &self,
        cameras: &[PlacedCamera],
        camera_name: Option<&str>,
        scene_element: &str,
    ) -> SceneError {
        let mut available: Vec<String> = cameras.iter().map(describe).collect();
        available.push("auto (the automatic camera)".into());
        let message = match camera_name {
            Some(name) if name.parse::<usize>().is_ok() => format!(
                "no camera or camera node is named {name:?}, and no node of the scene has \
                 cameras[{name}]; available: {}",
                available.join(", ")
            ),
            Some(name) => format!(
                "no camera or camera node is named {name:?}; available: {}",
                available.join(", ")
            ),
            None => format!(
                "orthographic cameras are not supported, and the scene has no perspective \
                 one; pick --camera auto ({})",
                available.join(", ")
            ),
        };
        self.err(format!("{scene_element} camera"), message)
    }

    /// The chosen camera, checked, and the index of its node in `all_placed`.
    fn perspective_camera(
        &self,
        all_placed: &[PlacedNode],
        chosen: &PlacedCamera,
    ) -> Result<(Camera, usize), SceneError> {
        let (placed, index, camera_json) = chosen;
        let element = describe(chosen);
        if !is_perspective(camera_json) {
            return Err(self.err(element, "orthographic cameras are not supported"));
        }
        let perspective = camera_json.perspective.as_ref().ok_or_else(|| {
            self.err(
                &element,
                "type is perspective but has no perspective object",
            )
        })?;
        let yfov = perspective.yfov;
        if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
            return Err(self.err(element, format!("yfov {yfov} is not in (0, pi)")));
        }
        let aspect_ratio = perspective.aspect_ratio;
        if let Some(aspect) = aspect_ratio.filter(|a| !(a.is_finite() && *a > 0.0)) {
            return Err(self.err(element, format!("aspectRatio {aspect} is not positive")));
        }
        let world_from_camera = rigid(placed.world_from_object)
            .ok_or_else(|| self.err(&element, "the node's transform is singular"))?;
        let name = camera_json
            .name
            .clone()
            .or_else(|| placed.node.name().map(str::to_string))
            .unwrap_or_else(|| format!("cameras[{index}]"));
        let lens = self.thin_lens(&placed.node)?;
        let node_index = all_placed
            .iter()
            .position(|p| p.node.index() == placed.node.index())
            .unwrap_or(0);
        Ok((
            Camera {
                name,
                world_from_camera,
                yfov,
                aspect_ratio,
                lens,
                automatic: false,
            },
            node_index,
        ))
    }

    /// `aperture_radius` and `focus_distance` (metres) from the camera node's extras: finite,
    /// aperture >= 0, focus > 0 (needed when the aperture is open). No aperture, or 0: a pinhole.
    pub(super) fn thin_lens(&self, node: &gltf::Node) -> Result<Option<ThinLens>, SceneError> {
        let element = format!("{}.extras", named("nodes", node.index(), node.name()));
        let Some(raw) = node.extras() else {
            return Ok(None);
        };
        let value: serde_json::Value = serde_json::from_str(raw.get())
            .map_err(|e| self.err(&element, format!("cannot parse: {e}")))?;
        let number = |key: &str| -> Result<Option<f32>, SceneError> {
            match value.get(key) {
                None => Ok(None),
                Some(v) => v
                    .as_f64()
                    .map(|x| x as f32)
                    .filter(|x| x.is_finite())
                    .map(Some)
                    .ok_or_else(|| {
                        self.err(&element, format!("{key} must be a finite number, not {v}"))
                    }),
            }
        };
        let aperture = number("aperture_radius")?;
        let focus = number("focus_distance")?;
        if let Some(a) = aperture.filter(|a| *a < 0.0) {
            return Err(self.err(
                &element,
                format!("aperture_radius {a} must be >= 0 (metres)"),
            ));
        }
        if let Some(f) = focus.filter(|f| *f <= 0.0) {
            return Err(self.err(&element, format!("focus_distance {f} must be > 0 (metres)")));
        }
        match (aperture.filter(|a| *a > 0.0), focus) {
            (None, _) => Ok(None),
            (Some(aperture_radius), Some(focus_distance)) => Ok(Some(ThinLens {
                aperture_radius,
                focus_distance,
            })),
            (Some(_), None) => Err(self.err(
                element,
                "aperture_radius > 0 needs a focus_distance (metres)",
            )),
        }
    }

    /// `{"shutter": [t0, t1]}` from the scene's extras (else the top-level or `asset` extras):
    /// two finite numbers, t0 <= t1 (equal: the scene is posed at that instant).
    pub(super) fn shutter(&self, scene: &gltf::Scene) -> Result<Option<[f32; 2]>, SceneError> {
        for (element, value) in self.scene_extras(scene, true)? {
            let Some(shutter) = value.get("shutter") else {
                continue;
            };
            let element = format!("{element}.shutter");
            let times: Option<Vec<f32>> = shutter.as_array().and_then(|a| {
                a.iter()
                    .map(|v| v.as_f64().map(|t| t as f32).filter(|t| t.is_finite()))
                    .collect()
            });
            return match times.as_deref() {
                Some(&[t0, t1]) if t0 <= t1 => Ok(Some([t0, t1])),
                Some(&[t0, t1]) => Err(self.err(
                    element,
                    format!("the shutter closes at {t1} before it opens at {t0}"),
                )),
                _ => Err(self.err(
                    element,
                    format!("must be [t0, t1], two finite numbers with t0 <= t1, not {shutter}"),
                )),
            };
        }
        Ok(None)
    }
}

/// `cameras[i] "name" on nodes[j] "name"`, the way a camera is named in errors.
fn describe((p, index, camera): &PlacedCamera) -> String {
    format!(
        "{} on {}",
        named("cameras", *index, camera.name.as_deref()),
        named("nodes", p.node.index(), p.node.name())
    )
}

fn is_perspective(camera: &json::camera::Camera) -> bool {
    camera.type_ == json::validation::Checked::Valid(json::camera::Type::Perspective)
}

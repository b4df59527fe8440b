//! KHR_lights_punctual: each light placed by its node, its colour times intensity checked, spot
//! and directional lights shining along the node's local -Z, spot cone angles checked
//! (`0 <= inner <= outer <= pi/2`, `outer > 0`).

use glam::{Mat4, Vec3};
use gltf::khr_lights_punctual::Kind as LightKind;

use super::{named, Importer};
use crate::scene::{DirectionalLight, PointLight, SceneError, SpotLight};

/// One KHR_lights_punctual light placed by its node.
pub(super) enum Punctual {
    Point(PointLight),
    Spot(SpotLight),
    Directional(DirectionalLight),
}

impl Importer<'_> {
    /// `light` on `node`, placed by the node's world transform `world_from_object`.
    pub(super) fn punctual_light(
        &self,
        node: &gltf::Node,
        light: &gltf::khr_lights_punctual::Light,
        world_from_object: Mat4,
    ) -> Result<Punctual, SceneError> {
        let light_element = named("KHR_lights_punctual.lights", light.index(), light.name());
        let node_element = named("nodes", node.index(), node.name());
        let element = format!("{light_element} (on {node_element})");
        let field = |name: &str| format!("{light_element}.spot.{name} (on {node_element})");
        let emitted = Vec3::from(light.color()) * light.intensity();
        if !emitted.is_finite() || emitted.min_element() < 0.0 {
            return Err(self.err(element, "color * intensity is negative or not finite"));
        }
        let name = light
            .name()
            .or(node.name())
            .map(str::to_string)
            .unwrap_or_else(|| format!("lights[{}]", light.index()));
        let position = world_from_object.transform_point3(Vec3::ZERO);
        // Spot and directional lights shine along the node's local -Z.
        let direction = world_from_object.transform_vector3(Vec3::NEG_Z);
        let unit_direction = || {
            let length = direction.length();
            if length.is_finite() && length > 0.0 {
                Ok(direction / length)
            } else {
                Err(self.err(
                    element.as_str(),
                    "the node's transform maps -Z to a zero or non-finite direction",
                ))
            }
        };
        Ok(match light.kind() {
            LightKind::Point => Punctual::Point(PointLight {
                name,
                position,
                intensity: emitted,
            }),
            LightKind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                let half_pi = std::f32::consts::FRAC_PI_2;
                if !(outer_cone_angle > 0.0 && outer_cone_angle <= half_pi) {
                    return Err(self.err(
                        field("outerConeAngle"),
                        format!("must be in (0, pi/2] radians, not {outer_cone_angle}"),
                    ));
                }
                if !(inner_cone_angle >= 0.0 && inner_cone_angle <= outer_cone_angle) {
                    return Err(self.err(
                        field("innerConeAngle"),
                        format!(
                            "must be in [0, outerConeAngle = {outer_cone_angle}] radians, not {inner_cone_angle}"
                        ),
                    ));
                }
                Punctual::Spot(SpotLight {
                    name,
                    position,
                    direction: unit_direction()?,
                    intensity: emitted,
                    inner_cone_angle,
                    outer_cone_angle,
                })
            }
            LightKind::Directional => Punctual::Directional(DirectionalLight {
                name,
                direction: unit_direction()?,
                illuminance: emitted,
            }),
        })
    }
}

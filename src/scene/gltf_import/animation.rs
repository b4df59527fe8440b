//! Node animations (DESIGN.md §5): the animation channels of the scene's nodes (translation,
//! rotation, scale; LINEAR with slerp for rotations, STEP; CUBICSPLINE rejected), and the finished
//! scene posed and bounded over the shutter with the [`Motion`] re-posing needs. Every sampler is
//! checked (accessor types and bounds, finite increasing times, one value per time) before it is
//! read. All channels of all animations play together; morph weights and skeletons are posed
//! once (`vertices.rs`), their animations counted as unplayed.

use std::collections::{HashMap, HashSet};

use glam::{Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};

use super::nodes::PlacedNode;
use super::{named, Importer};
use crate::scene::motion::{Channel, Interpolation, Motion, MotionNode, ObjectTriangle};
use crate::scene::{Scene, SceneError};

/// What the import gathered for re-posing: each triangle's node and object-space vertices, each
/// punctual light's node and the camera's node (indices into the traversal's list).
pub(super) struct MotionSources {
    pub triangles: Vec<ObjectTriangle>,
    pub point_light_nodes: Vec<u32>,
    pub spot_light_nodes: Vec<u32>,
    pub directional_light_nodes: Vec<u32>,
    pub camera_node: Option<u32>,
}

/// Counts of animated nodes whose animations are not played ([`Importer::unplayed_animations`]).
struct Unplayed {
    morph_weights: usize,
    skeleton: usize,
}

/// One animation channel's values, by the property it animates.
enum SamplerOutputs {
    Translation(Vec<Vec3>),
    Rotation(Vec<Quat>),
    Scale(Vec<Vec3>),
}

impl Importer<'_> {
    /// The finished scene: with a shutter of positive length and animated nodes above a mesh,
    /// light or the camera, posed at the shutter's start with [`Motion`] kept and the bounds taken
    /// over the shutter; with a zero-length shutter, posed once at that instant; without a
    /// shutter, at the static transforms (the animated nodes counted).
    pub(super) fn with_motion(
        &self,
        gltf_scene: &gltf::Scene,
        mut scene: Scene,
        placed: &[PlacedNode],
        sources: MotionSources,
        scene_element: &str,
    ) -> Result<Scene, SceneError> {
        let shutter = self.shutter(gltf_scene)?;
        let nodes = self.motion_nodes(placed)?;
        // Animated nodes that move something: a mesh, a light or the camera at or below them.
        let carries = |p: &PlacedNode| {
            p.node.mesh().is_some() || p.node.light().is_some() || p.node.camera().is_some()
        };
        let mut moving = false;
        for (index, p) in placed.iter().enumerate() {
            let mut ancestor = Some(index).filter(|_| carries(p));
            while let Some(a) = ancestor {
                moving |= nodes.get(a).is_some_and(MotionNode::is_animated);
                ancestor = nodes.get(a).and_then(|n| n.parent);
            }
        }
        let animated = nodes.iter().filter(|n| n.is_animated()).count();
        // Skins and morph targets are posed once (vertices.rs): these animations never play.
        let unplayed = self.unplayed_animations(placed, &nodes);

        match shutter {
            Some([t0, t1]) if moving => {
                let motion = Motion {
                    shutter: [t0, t1],
                    nodes,
                    triangles: sources.triangles,
                    point_light_nodes: sources.point_light_nodes,
                    spot_light_nodes: sources.spot_light_nodes,
                    directional_light_nodes: sources.directional_light_nodes,
                    camera_node: sources.camera_node,
                };
                let times = motion.bounding_times();
                scene.motion = Some(motion);
                // Posed at the shutter's start; the bounds cover the whole shutter.
                let mut posed = scene.at_time(t0);
                let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
                for t in times {
                    let (a, b) = scene.at_time(t).posed_bounds();
                    (lo, hi) = (lo.min(a), hi.max(b));
                }
                if !(lo.is_finite() && hi.is_finite()) {
                    return Err(self.err(
                        format!("{scene_element} animations"),
                        "the animated scene leaves finite space within the shutter",
                    ));
                }
                (posed.bounds_min, posed.bounds_max) = (lo, hi);
                if t1 > t0 {
                    posed.motion = scene.motion.take();
                }
                scene = posed;
                scene.stats.unused_animated_nodes = unplayed.morph_weights + unplayed.skeleton;
            }
            _ => {
                scene.stats.unused_animated_nodes = if moving {
                    animated + unplayed.morph_weights
                } else {
                    unplayed.morph_weights + unplayed.skeleton
                };
                (scene.bounds_min, scene.bounds_max) = scene.posed_bounds();
            }
        }
        Ok(scene)
    }

    /// Animations that a skinned or morphed mesh would need but that are never played: nodes
    /// with animated morph weights, and animated nodes at or above a skin's joints (counted when
    /// they move no mesh, light or camera of their own).
    fn unplayed_animations(&self, placed: &[PlacedNode], nodes: &[MotionNode]) -> Unplayed {
        let in_scene: HashSet<usize> = placed.iter().map(|p| p.node.index()).collect();
        let weights: HashSet<usize> = self
            .document
            .animations()
            .flat_map(|a| a.channels())
            .filter(|c| c.target().property() == gltf::animation::Property::MorphTargetWeights)
            .map(|c| c.target().node().index())
            .filter(|n| in_scene.contains(n))
            .collect();
        let joints: HashSet<usize> = placed
            .iter()
            .filter_map(|p| p.node.skin())
            .flat_map(|skin| skin.joints().map(|j| j.index()).collect::<Vec<_>>())
            .collect();
        let mut skeleton = HashSet::new();
        for (index, p) in placed.iter().enumerate() {
            let mut ancestor = Some(index).filter(|_| joints.contains(&p.node.index()));
            while let Some(a) = ancestor {
                let carries = placed.get(a).is_some_and(|p| {
                    p.node.mesh().is_some() || p.node.light().is_some() || p.node.camera().is_some()
                });
                if nodes.get(a).is_some_and(MotionNode::is_animated) && !carries {
                    skeleton.insert(a);
                }
                ancestor = nodes.get(a).and_then(|n| n.parent);
            }
        }
        Unplayed {
            morph_weights: weights.len(),
            skeleton: skeleton.len(),
        }
    }

    /// Every placed node with its static transform and the animation channels that target it.
    pub(super) fn motion_nodes(
        &self,
        placed: &[PlacedNode],
    ) -> Result<Vec<MotionNode>, SceneError> {
        let mut nodes = Vec::with_capacity(placed.len());
        let mut by_gltf_index = HashMap::new();
        for (index, p) in placed.iter().enumerate() {
            by_gltf_index.insert(p.node.index(), index);
            nodes.push(self.static_motion_node(p)?);
        }
        for animation in self.document.animations() {
            let animation_name = named("animations", animation.index(), animation.name());
            for channel in animation.channels() {
                let element = format!("{animation_name} channels[{}]", channel.index());
                // Channels on nodes outside the scene move nothing that is rendered.
                let Some(&index) = by_gltf_index.get(&channel.target().node().index()) else {
                    continue;
                };
                self.add_channel(&mut nodes[index], &channel, &element)?;
            }
        }
        Ok(nodes)
    }

    /// A placed node with its static transform: a matrix, or translation, rotation and scale.
    fn static_motion_node(&self, p: &PlacedNode) -> Result<MotionNode, SceneError> {
        let name = named("nodes", p.node.index(), p.node.name());
        let (matrix, translation, rotation, scale) = match p.node.transform() {
            gltf::scene::Transform::Matrix { .. } => (
                Some(self.local_transform(&p.node, &name)?),
                Vec3::ZERO,
                Quat::IDENTITY,
                Vec3::ONE,
            ),
            gltf::scene::Transform::Decomposed {
                translation,
                rotation,
                scale,
            } => {
                // local_transform has checked the quaternion.
                self.local_transform(&p.node, &name)?;
                let rotation = Quat::from_array(rotation);
                (
                    None,
                    Vec3::from(translation),
                    rotation / rotation.length(),
                    Vec3::from(scale),
                )
            }
        };
        Ok(MotionNode {
            name,
            parent: p.parent,
            matrix,
            translation,
            rotation,
            scale,
            translation_channel: None,
            rotation_channel: None,
            scale_channel: None,
        })
    }

    /// Reads `channel` (named `element`) into `node`; a second channel on the same property of a
    /// node, or one on a node with a matrix, is an error.
    fn add_channel(
        &self,
        node: &mut MotionNode,
        channel: &gltf::animation::Channel,
        element: &str,
    ) -> Result<(), SceneError> {
        let property = channel.target().property();
        if property == gltf::animation::Property::MorphTargetWeights {
            return Ok(()); // morph targets stay at their default weights (vertices.rs)
        }
        if node.matrix.is_some() {
            return Err(self.err(
                element,
                format!(
                    "animates {}, which has a matrix (glTF animates only TRS nodes)",
                    node.name
                ),
            ));
        }
        let (times, interpolation) = self.sampler_times(channel, element)?;
        let outputs = self.sampler_outputs(channel, element, property, times.len())?;
        let duplicate = match outputs {
            SamplerOutputs::Translation(values) => node
                .translation_channel
                .replace(Channel {
                    times,
                    values,
                    interpolation,
                })
                .is_some(),
            SamplerOutputs::Rotation(values) => node
                .rotation_channel
                .replace(Channel {
                    times,
                    values,
                    interpolation,
                })
                .is_some(),
            SamplerOutputs::Scale(values) => node
                .scale_channel
                .replace(Channel {
                    times,
                    values,
                    interpolation,
                })
                .is_some(),
        };
        if duplicate {
            return Err(self.err(
                element,
                format!(
                    "{} {property:?} is animated by more than one channel",
                    node.name
                ),
            ));
        }
        Ok(())
    }

    /// A channel's keyframe times (finite, strictly increasing) and interpolation.
    fn sampler_times(
        &self,
        channel: &gltf::animation::Channel,
        element: &str,
    ) -> Result<(Vec<f32>, Interpolation), SceneError> {
        let sampler = channel.sampler();
        let sampler_element = format!("{element} sampler {}", sampler.index());
        let interpolation = match sampler.interpolation() {
            gltf::animation::Interpolation::Linear => Interpolation::Linear,
            gltf::animation::Interpolation::Step => Interpolation::Step,
            gltf::animation::Interpolation::CubicSpline => {
                return Err(self.err(
                    sampler_element,
                    "CUBICSPLINE interpolation is not supported (use LINEAR or STEP)",
                ))
            }
        };
        let input = sampler.input();
        let input_element = format!("{sampler_element} input accessor {}", input.index());
        self.check_accessor(&input, &input_element, &[DataType::F32], Dimensions::Scalar)?;
        let times: Vec<f32> = channel
            .reader(|b| self.buffers.get(b.index()).map(Vec::as_slice))
            .read_inputs()
            .ok_or_else(|| self.err(&input_element, "cannot be read"))?
            .collect();
        if let Some(i) = times.iter().position(|t| !t.is_finite()) {
            return Err(self.err(input_element, format!("keyframe time {i} is not finite")));
        }
        if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(self.err(
                input_element,
                format!(
                    "keyframe times must increase: time {} is {} after {}",
                    i + 1,
                    times[i + 1],
                    times[i]
                ),
            ));
        }
        Ok((times, interpolation))
    }

    /// A channel's output values, one per keyframe time.
    fn sampler_outputs(
        &self,
        channel: &gltf::animation::Channel,
        element: &str,
        property: gltf::animation::Property,
        keyframes: usize,
    ) -> Result<SamplerOutputs, SceneError> {
        use gltf::animation::util::ReadOutputs;
        use gltf::animation::Property;
        let sampler = channel.sampler();
        let output = sampler.output();
        let output_element = format!(
            "{element} sampler {} output accessor {}",
            sampler.index(),
            output.index()
        );
        let dimensions = if property == Property::Rotation {
            Dimensions::Vec4
        } else {
            Dimensions::Vec3
        };
        self.check_accessor(&output, &output_element, &[DataType::F32], dimensions)?;
        if output.count() != keyframes {
            return Err(self.err(
                output_element,
                format!(
                    "has {} values for {keyframes} keyframe times (input accessor {}); \
                     LINEAR and STEP need one value per time",
                    output.count(),
                    sampler.input().index()
                ),
            ));
        }
        let reader = channel.reader(|b| self.buffers.get(b.index()).map(Vec::as_slice));
        let cannot = || self.err(&output_element, "cannot be read");
        let finite = |values: &[Vec3]| match values.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(self.err(&output_element, format!("value {i} is not finite"))),
            None => Ok(()),
        };
        match reader.read_outputs().ok_or_else(cannot)? {
            ReadOutputs::Translations(values) => {
                let values: Vec<Vec3> = values.map(Vec3::from).collect();
                finite(&values)?;
                Ok(SamplerOutputs::Translation(values))
            }
            ReadOutputs::Scales(values) => {
                let values: Vec<Vec3> = values.map(Vec3::from).collect();
                finite(&values)?;
                Ok(SamplerOutputs::Scale(values))
            }
            ReadOutputs::Rotations(values) => {
                let mut rotations = Vec::with_capacity(keyframes);
                for (i, q) in values.into_f32().enumerate() {
                    let q = Quat::from_array(q);
                    let length = q.length();
                    if !(length.is_finite() && length > 0.0) {
                        return Err(self.err(
                            &output_element,
                            format!("rotation {i} is not a valid quaternion"),
                        ));
                    }
                    rotations.push(q / length);
                }
                Ok(SamplerOutputs::Rotation(rotations))
            }
            ReadOutputs::MorphTargetWeights(_) => Err(cannot()),
        }
    }
}

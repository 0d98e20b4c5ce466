// scene/gltf_animation.h - glTF 2.0 animations (the specification's
// "Animations" and Appendix C): channels on a node's translation, rotation,
// scale and morph weights, and through KHR_animation_pointer on the light
// and camera properties a render needs (a light's color, intensity, range
// and spot cone angles; a perspective camera's yfov). Samplers interpolate
// STEP, LINEAR (rotations by shortest-arc slerp) and CUBICSPLINE (Hermite
// with tangents per second, the in/value/out layout, rotations
// renormalized); times outside the keys clamp to the first or last value.
//
// Read from the parsed document (not tinygltf, which cannot read a channel
// without target.node) and validated before anything renders: times finite,
// non-negative and strictly increasing, output counts that match, finite
// values, targets that exist (a node with a matrix is refused, as the
// specification forbids animating one), one channel per target in an
// animation. A bad animation throws SceneError naming the JSON path.
#pragma once

#include "scene/gltf_nodes.h"

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace hbig {

enum class Interpolation : std::uint8_t { Step, Linear, CubicSpline };

/// What a channel drives.
enum class AnimatedProperty : std::uint8_t {
    Translation,  ///< node, 3 numbers
    Rotation,     ///< node, unit quaternion (x, y, z, w)
    Scale,        ///< node, 3 numbers
    Weights,      ///< node's morph weights, one per target of its mesh
    LightColor,   ///< KHR_lights_punctual light, 3 numbers
    LightIntensity,
    LightRange,
    SpotInner,  ///< spot.innerConeAngle
    SpotOuter,  ///< spot.outerConeAngle
    CameraYfov,  ///< perspective.yfov
};

/// Components a property's value has (Weights: given by the target).
int property_components(AnimatedProperty p);

/// One sampler: key times and output values (components per value, three
/// values per key for CUBICSPLINE: in-tangent, value, out-tangent).
struct AnimationSampler {
    std::vector<float> times;   ///< finite, >= 0, strictly increasing; at least one (two for CUBICSPLINE)
    std::vector<float> values;  ///< times.size() * components (x 3 for CUBICSPLINE)
    int components = 0;
    Interpolation interpolation = Interpolation::Linear;
    /// The value at time t (seconds) into out[0..components): clamped
    /// outside the keys; a Rotation's normalized.
    void sample(double t, bool rotation, float* out) const;
};

struct AnimationChannel {
    std::uint32_t sampler = 0;
    std::uint32_t target = 0;  ///< node, light or camera index, by property
    AnimatedProperty property = AnimatedProperty::Translation;
};

struct Animation {
    std::string name;  ///< the file's, or "animations[i]"
    std::vector<AnimationSampler> samplers;
    std::vector<AnimationChannel> channels;
    double start = 0, end = 0;  ///< first and last key time of all its samplers
};

/// Every animation of a validated document (doc's DOM, tinygltf's model for
/// the accessors, nodes for the targets). Channels that KHR_animation_pointer
/// points at something else (materials, say) are dropped, each pointer
/// named once in *warnings. Throws SceneError ("FILE: animations[i]...").
std::vector<Animation> read_animations(const simdjson::dom::element& doc, const tinygltf::Model& model, const GltfNodes& nodes,
                                       const std::string& file, std::vector<std::string>* warnings);

/// A node's rest transform as translation, rotation and scale (its
/// document's; identity parts where absent). Nodes an animation targets
/// have no matrix (read_animations refuses one).
struct NodeTrs {
    glm::dvec3 translation{0.0};
    glm::dquat rotation{1.0, 0.0, 0.0, 0.0};  ///< w, x, y, z
    glm::dvec3 scale{1.0};
    /// translate * rotate * scale, composed as the node table composes a
    /// node's TRS (so a pose written to a file reads back bit for bit).
    glm::dmat4 matrix() const;
};

/// The pose at time t of the animations `which` (indices into animations;
/// all of them play together when empty): nodes' TRS and weights, lights'
/// and cameras' properties. Untouched entries keep the document's values.
struct ScenePose {
    struct Node {
        std::uint32_t index = 0;
        NodeTrs trs;
        bool transform = false;            ///< translation, rotation or scale is animated
        bool weights = false;              ///< the weights are animated
        std::vector<double> weight_values;  ///< when weights
    };
    std::vector<Node> nodes;  ///< the animated nodes, ascending
    struct Light {
        std::uint32_t index = 0;
        std::optional<glm::dvec3> color;
        std::optional<double> intensity, range, inner_cone, outer_cone;
    };
    std::vector<Light> lights;  ///< the animated lights, ascending
    std::vector<std::pair<std::uint32_t, double>> camera_yfov;  ///< (camera, yfov)
};

class AnimationSet {
public:
    AnimationSet() = default;
    /// animations read from doc; the nodes' rest TRS kept for those animated.
    AnimationSet(const simdjson::dom::element& doc, std::vector<Animation> animations);
    const std::vector<Animation>& animations() const { return animations_; }
    bool empty() const { return animations_.empty(); }
    /// The animation named name, or of index name; throws Error listing them.
    std::size_t find(const std::string& name) const;
    /// The pose at time t of animations which (all when empty).
    ScenePose pose(double t, const std::vector<std::size_t>& which) const;
    /// Earliest start and latest end of animations which (all when empty).
    std::pair<double, double> range(const std::vector<std::size_t>& which) const;

private:
    std::vector<Animation> animations_;
    std::vector<std::pair<std::uint32_t, NodeTrs>> rest_;  ///< animated nodes' rest TRS, ascending
    std::vector<std::uint32_t> node_slots_, light_slots_;  ///< the targeted nodes and lights, ascending
    std::vector<std::vector<std::uint32_t>> channel_slots_;  ///< per animation, per channel: its target's slot
};

/// nodes with pose applied (the posed local transforms, weights and light
/// fields); cameras' yfov are the converter's (scene/gltf_loader.cpp).
void apply_pose(const ScenePose& pose, GltfNodes& nodes);

}  // namespace hbig

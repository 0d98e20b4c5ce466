#include "scene/gltf_animation.h"

#include "scene/gltf_accessor.h"
#include "scene/gltf_json.h"
#include "scene/scene.h"

#include <glm/gtc/matrix_transform.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <set>

namespace hbig {
namespace {

using json::element;

std::string at(const std::string& base, const char* array, std::size_t i) { return base + "." + array + "[" + std::to_string(i) + "]"; }

[[noreturn]] void fail(const std::string& file, const std::string& path, const std::string& what)
{
    throw SceneError(file + ": " + path + ": " + what);
}

/// A JSON pointer's tokens ("/a/b/0" -> a, b, 0); ~1 and ~0 unescaped.
std::vector<std::string> pointer_tokens(std::string_view p)
{
    std::vector<std::string> out;
    if (p.empty() || p[0] != '/') return out;
    std::size_t i = 1;
    while (true) {
        const std::size_t j = p.find('/', i);
        std::string t(p.substr(i, j == std::string_view::npos ? std::string_view::npos : j - i));
        for (std::size_t k = 0; (k = t.find('~', k)) != std::string::npos; ++k)
            if (k + 1 < t.size()) t.replace(k, 2, t[k + 1] == '1' ? "/" : "~");
        out.push_back(std::move(t));
        if (j == std::string_view::npos) break;
        i = j + 1;
    }
    return out;
}

/// t as an index below n, or nullopt.
std::optional<std::uint32_t> index_token(const std::string& t, std::size_t n)
{
    std::uint32_t v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size() || t.empty() || (t.size() > 1 && t[0] == '0') || v >= n) return std::nullopt;
    return v;
}

struct Target {
    AnimatedProperty property;
    std::uint32_t index;
};

/// What a KHR_animation_pointer pointer drives, among the ones read; nullopt
/// for another property. An index out of range fails.
std::optional<Target> pointer_target(const std::string& pointer, const GltfNodes& nodes, const tinygltf::Model& model,
                                     const std::string& file, const std::string& path)
{
    const std::vector<std::string> t = pointer_tokens(pointer);
    const auto index = [&](const std::string& token, std::size_t n, const char* what) {
        const std::optional<std::uint32_t> i = index_token(token, n);
        if (!i) fail(file, path, "pointer \"" + pointer + "\": no " + what + " " + token + " (" + std::to_string(n) + " defined)");
        return *i;
    };
    if (t.size() == 3 && t[0] == "nodes") {
        const std::uint32_t i = index(t[1], nodes.nodes.size(), "node");
        if (t[2] == "translation") return Target{AnimatedProperty::Translation, i};
        if (t[2] == "rotation") return Target{AnimatedProperty::Rotation, i};
        if (t[2] == "scale") return Target{AnimatedProperty::Scale, i};
        if (t[2] == "weights") return Target{AnimatedProperty::Weights, i};
        return std::nullopt;
    }
    if (t.size() >= 5 && t[0] == "extensions" && t[1] == "KHR_lights_punctual" && t[2] == "lights") {
        const std::uint32_t i = index(t[3], nodes.lights.size(), "light");
        if (t.size() == 5 && t[4] == "color") return Target{AnimatedProperty::LightColor, i};
        if (t.size() == 5 && t[4] == "intensity") return Target{AnimatedProperty::LightIntensity, i};
        if (t.size() == 5 && t[4] == "range") return Target{AnimatedProperty::LightRange, i};
        if (t.size() == 6 && t[4] == "spot" && t[5] == "innerConeAngle") return Target{AnimatedProperty::SpotInner, i};
        if (t.size() == 6 && t[4] == "spot" && t[5] == "outerConeAngle") return Target{AnimatedProperty::SpotOuter, i};
        return std::nullopt;
    }
    if (t.size() == 4 && t[0] == "cameras" && t[2] == "perspective" && t[3] == "yfov") {
        const std::uint32_t i = index(t[1], model.cameras.size(), "camera");
        if (model.cameras[i].type != "perspective") fail(file, path, "pointer \"" + pointer + "\": camera " + t[1] + " is not perspective");
        return Target{AnimatedProperty::CameraYfov, i};
    }
    return std::nullopt;
}

/// The morph targets of node's mesh (0 without a mesh).
std::size_t morph_targets(const GltfNodes& nodes, const tinygltf::Model& model, std::uint32_t node)
{
    const int mesh = nodes.nodes[node].mesh;
    if (mesh < 0) return 0;
    std::size_t n = 0;
    for (const tinygltf::Primitive& p : model.meshes[std::size_t(mesh)].primitives) n = std::max(n, p.targets.size());
    return n;
}

bool has_matrix(const std::vector<element>& nodes, std::size_t node)
{
    return node < nodes.size() && json::member(nodes[node], "matrix").has_value();
}

/// A node's rest TRS (nodes: the document's, for random access).
NodeTrs node_trs(const std::vector<element>& nodes, std::size_t node)
{
    NodeTrs trs;
    if (node >= nodes.size()) return trs;
    const auto numbers = [&](const char* key, double* out, std::size_t n) {
        const std::optional<element> a = json::member(nodes[node], key);
        if (!a || !a->is_array()) return false;
        std::size_t k = 0;
        for (const element x : json::as_array(*a))
            if (k < n) out[k++] = x.get_double().value_unsafe();
        return k == n;
    };
    double t[3], r[4], s[3];
    if (numbers("translation", t, 3)) trs.translation = {t[0], t[1], t[2]};
    if (numbers("rotation", r, 4)) trs.rotation = glm::dquat(r[3], r[0], r[1], r[2]);
    if (numbers("scale", s, 3)) trs.scale = {s[0], s[1], s[2]};
    return trs;
}

/// The sampler's accessor index field (an id, by the schema).
int accessor_field(const element& s, const char* key) { return int(json::member(s, key)->get_int64().value_unsafe()); }

/// A sampler whose channels drive a target of `components` numbers
/// (`weights`: a mesh's morph weights, SCALAR outputs); rotations and
/// weights may be normalized integers, the rest FLOAT (glTF 2.0, 5.4).
AnimationSampler read_sampler(const element& s, const tinygltf::Model& model, const std::string& file, const std::string& path,
                              int components, bool weights, bool integers)
{
    AnimationSampler out;
    std::string interpolation = "LINEAR";
    if (const auto i = json::member(s, "interpolation"); i && i->is_string()) interpolation = std::string(i->get_string().value_unsafe());
    if (interpolation == "STEP") out.interpolation = Interpolation::Step;
    else if (interpolation == "LINEAR") out.interpolation = Interpolation::Linear;
    else if (interpolation == "CUBICSPLINE") out.interpolation = Interpolation::CubicSpline;
    else fail(file, path + ".interpolation", "must be LINEAR, STEP or CUBICSPLINE (is \"" + interpolation + "\")");
    const int input = accessor_field(s, "input"), output = accessor_field(s, "output");
    for (const auto& [key, id] : {std::pair<const char*, int>{"input", input}, {"output", output}})
        if (id < 0 || std::size_t(id) >= model.accessors.size())
            fail(file, path + "." + key, "accessor " + std::to_string(id) + " out of range (" + std::to_string(model.accessors.size()) + " defined)");
    const tinygltf::Accessor& in = model.accessors[std::size_t(input)];
    if (in.type != TINYGLTF_TYPE_SCALAR || in.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
        fail(file, path + ".input", "accessor " + std::to_string(input) + " must be SCALAR FLOAT (key times in seconds)");
    out.times = read_accessor_floats(model, in);
    if (out.times.empty()) fail(file, path + ".input", "no key times");
    for (std::size_t k = 0; k < out.times.size(); ++k) {
        if (!std::isfinite(out.times[k]) || out.times[k] < 0.0f)
            fail(file, path + ".input", "key time " + std::to_string(k) + " is negative or not finite");
        if (k > 0 && !(out.times[k] > out.times[k - 1]))
            fail(file, path + ".input", "key times must increase strictly (time " + std::to_string(k) + " is not after time " +
                                             std::to_string(k - 1) + ")");
    }
    const bool cubic = out.interpolation == Interpolation::CubicSpline;
    if (cubic && out.times.size() < 2) fail(file, path, "CUBICSPLINE needs at least two keys");
    const tinygltf::Accessor& o = model.accessors[std::size_t(output)];
    const int per_element = weights ? 1 : components;
    if (accessor_components(o) != per_element)
        fail(file, path + ".output", "accessor " + std::to_string(output) + " must have " + std::to_string(per_element) +
                                         " component(s) per element for its target");
    const bool normalized_int = o.normalized && o.componentType >= TINYGLTF_COMPONENT_TYPE_BYTE &&
                                o.componentType <= TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    if (o.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT && !(integers && normalized_int))
        fail(file, path + ".output", "accessor " + std::to_string(output) + " must be FLOAT" +
                                         (integers ? std::string(" or normalized bytes or shorts") : std::string()));
    const std::size_t keys = out.times.size();
    const std::size_t expected = keys * std::size_t(components / per_element) * (cubic ? 3 : 1);
    if (o.count != expected)
        fail(file, path + ".output", "accessor " + std::to_string(output) + " has " + std::to_string(o.count) + " elements for " +
                                         std::to_string(keys) + " keys (expected " + std::to_string(expected) + ")");
    out.values = read_accessor_floats(model, o);
    for (std::size_t k = 0; k < out.values.size(); ++k)
        if (!std::isfinite(out.values[k])) fail(file, path + ".output", "value " + std::to_string(k) + " is not finite");
    out.components = components;
    return out;
}

/// The components a property's value has (0 for weights: its mesh's targets).
int expected_components(AnimatedProperty p) { return p == AnimatedProperty::Weights ? 0 : property_components(p); }

}  // namespace

int property_components(AnimatedProperty p)
{
    switch (p) {
        case AnimatedProperty::Translation:
        case AnimatedProperty::Scale:
        case AnimatedProperty::LightColor: return 3;
        case AnimatedProperty::Rotation: return 4;
        case AnimatedProperty::Weights: return 0;
        default: return 1;
    }
}

void AnimationSampler::sample(double t, bool rotation, float* out) const
{
    const std::size_t c = std::size_t(components), n = times.size();
    const bool cubic = interpolation == Interpolation::CubicSpline;
    const auto value = [&](std::size_t k) { return &values[(cubic ? 3 * k + 1 : k) * c]; };
    const auto finish = [&](const double* v) {
        double len = 1.0;
        if (rotation) {
            len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
            if (!(len > 0.0)) len = 1.0;
        }
        for (std::size_t i = 0; i < c; ++i) out[i] = float(v[i] / len);
    };
    double v[64];
    std::vector<double> big;
    double* r = c <= 64 ? v : (big.resize(c), big.data());
    const auto copy = [&](std::size_t k) {
        const float* src = value(k);
        for (std::size_t i = 0; i < c; ++i) r[i] = double(src[i]);
        finish(r);
    };
    if (n == 1 || !(t > double(times[0]))) return copy(0);
    if (t >= double(times[n - 1])) return copy(n - 1);
    const std::size_t k = std::size_t(std::upper_bound(times.begin(), times.end(), float(t)) - times.begin());
    // times[k - 1] <= t < times[k] (float(t) rounding can land one key late).
    std::size_t a = k == 0 ? 0 : k - 1;
    if (a + 1 < n && t >= double(times[a + 1])) ++a;
    while (a > 0 && t < double(times[a])) --a;
    if (interpolation == Interpolation::Step) return copy(a);
    const double t0 = times[a], t1 = times[a + 1], td = t1 - t0, u = (t - t0) / td;
    const float* p0 = value(a);
    const float* p1 = value(a + 1);
    if (interpolation == Interpolation::Linear) {
        if (rotation) {
            // Shortest-arc slerp (Appendix C): the far quaternion's sign flipped when the dot is negative.
            double d = 0;
            for (int i = 0; i < 4; ++i) d += double(p0[i]) * double(p1[i]);
            const double s = d < 0 ? -1.0 : 1.0;
            d = std::fabs(d);
            double w0 = 1.0 - u, w1 = u;
            if (d < 1.0 - 1e-9) {
                const double angle = std::acos(std::min(d, 1.0)), sin_a = std::sin(angle);
                w0 = std::sin((1.0 - u) * angle) / sin_a;
                w1 = std::sin(u * angle) / sin_a;
            }
            for (int i = 0; i < 4; ++i) r[i] = w0 * double(p0[i]) + s * w1 * double(p1[i]);
            return finish(r);
        }
        for (std::size_t i = 0; i < c; ++i) r[i] = double(p0[i]) + (double(p1[i]) - double(p0[i])) * u;
        return finish(r);
    }
    // CUBICSPLINE: Hermite with the out-tangent of key a and the in-tangent
    // of key a + 1, both per second (hence times td).
    const float* b0 = p0 + c;  // out-tangent of a
    const float* a1 = p1 - c;  // in-tangent of a + 1
    const double u2 = u * u, u3 = u2 * u;
    const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
    for (std::size_t i = 0; i < c; ++i)
        r[i] = h00 * double(p0[i]) + td * h10 * double(b0[i]) + h01 * double(p1[i]) + td * h11 * double(a1[i]);
    finish(r);
}

glm::dmat4 NodeTrs::matrix() const
{
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), translation);
    m *= glm::mat4_cast(rotation);
    return glm::scale(m, scale);
}

std::vector<Animation> read_animations(const element& doc, const tinygltf::Model& model, const GltfNodes& nodes, const std::string& file,
                                       std::vector<std::string>* warnings)
{
    std::vector<Animation> out;
    const std::vector<element> list = json::items(doc, "animations");
    const std::vector<element> node_list = list.empty() ? std::vector<element>() : json::items(doc, "nodes");
    std::set<std::string> warned;
    for (std::size_t a = 0; a < list.size(); ++a) {
        const std::string path = "animations[" + std::to_string(a) + "]";
        Animation anim;
        if (const auto n = json::member(list[a], "name"); n && n->is_string()) anim.name = std::string(n->get_string().value_unsafe());
        if (anim.name.empty()) anim.name = path;
        const std::vector<element> samplers = json::items(list[a], "samplers");
        const std::vector<element> channels = json::items(list[a], "channels");
        // Channels first: a sampler's components follow its target (weights).
        std::vector<int> components(samplers.size(), -1);
        std::vector<char> is_weights(samplers.size(), 0), integers(samplers.size(), 0);
        std::vector<Target> targets;
        std::vector<std::uint32_t> sampler_of;
        std::set<std::pair<int, std::uint32_t>> seen;
        for (std::size_t c = 0; c < channels.size(); ++c) {
            const std::string cpath = at(path, "channels", c);
            const std::uint32_t sampler = std::uint32_t(json::member(channels[c], "sampler")->get_int64().value_unsafe());
            if (sampler >= samplers.size())
                fail(file, cpath + ".sampler", "sampler " + std::to_string(sampler) + " out of range (" + std::to_string(samplers.size()) + " defined)");
            const element target = *json::member(channels[c], "target");
            const std::string tpath = cpath + ".target";
            const std::string kind(json::member(target, "path")->get_string().value_unsafe());
            std::optional<Target> t;
            if (kind == "pointer") {
                const auto ext = json::member(target, "extensions");
                const auto ptr = ext ? json::member(*ext, "KHR_animation_pointer") : std::nullopt;
                const auto p = ptr ? json::member(*ptr, "pointer") : std::nullopt;
                if (!p || !p->is_string()) fail(file, tpath, "path \"pointer\" needs extensions.KHR_animation_pointer.pointer (a string)");
                const std::string pointer(p->get_string().value_unsafe());
                t = pointer_target(pointer, nodes, model, file, tpath + ".extensions.KHR_animation_pointer.pointer");
                if (!t) {
                    if (warnings && warned.insert(pointer).second)
                        warnings->push_back(file + ": " + tpath + ": KHR_animation_pointer \"" + pointer + "\" is not animated (hbig animates nodes, lights and camera yfov)");
                    continue;
                }
            } else {
                const auto node = json::member(target, "node");
                if (!node) {
                    if (warnings) warnings->push_back(file + ": " + tpath + ": no node; channel ignored (as the specification says)");
                    continue;
                }
                const std::int64_t n = node->get_int64().value_unsafe();
                if (n < 0 || std::size_t(n) >= nodes.nodes.size())
                    fail(file, tpath + ".node", "node " + std::to_string(n) + " out of range (" + std::to_string(nodes.nodes.size()) + " defined)");
                if (kind == "translation") t = Target{AnimatedProperty::Translation, std::uint32_t(n)};
                else if (kind == "rotation") t = Target{AnimatedProperty::Rotation, std::uint32_t(n)};
                else if (kind == "scale") t = Target{AnimatedProperty::Scale, std::uint32_t(n)};
                else if (kind == "weights") t = Target{AnimatedProperty::Weights, std::uint32_t(n)};
                else fail(file, tpath + ".path", "must be translation, rotation, scale, weights or pointer (is \"" + kind + "\")");
            }
            const bool node_target = t->property <= AnimatedProperty::Weights;
            if (node_target && t->property != AnimatedProperty::Weights && has_matrix(node_list, t->index))
                fail(file, tpath, "node " + std::to_string(t->index) + " has a matrix, and an animated node must not (glTF 2.0, 5.25)");
            int want = expected_components(t->property);
            if (t->property == AnimatedProperty::Weights) {
                const std::size_t m = morph_targets(nodes, model, t->index);
                if (m == 0) fail(file, tpath, "weights of node " + std::to_string(t->index) + ", whose mesh has no morph targets");
                want = int(m);
            }
            if (!seen.insert({int(t->property), t->index}).second)
                fail(file, tpath, "a second channel of this animation on the same target");
            if (components[sampler] >= 0 && components[sampler] != want)
                fail(file, cpath + ".sampler", "sampler " + std::to_string(sampler) + " drives targets of different sizes");
            components[sampler] = want;
            is_weights[sampler] = t->property == AnimatedProperty::Weights;
            integers[sampler] = t->property == AnimatedProperty::Weights || t->property == AnimatedProperty::Rotation;
            targets.push_back(*t);
            sampler_of.push_back(sampler);
        }
        std::map<std::uint32_t, std::uint32_t> remap;  // used samplers only, in order
        for (std::size_t s = 0; s < samplers.size(); ++s) {
            if (components[s] < 0) continue;
            remap[std::uint32_t(s)] = std::uint32_t(anim.samplers.size());
            anim.samplers.push_back(
                read_sampler(samplers[s], model, file, at(path, "samplers", s), components[s], is_weights[s], integers[s]));
        }
        for (std::size_t c = 0; c < targets.size(); ++c)
            anim.channels.push_back({remap.at(sampler_of[c]), targets[c].index, targets[c].property});
        bool first = true;
        for (const AnimationSampler& s : anim.samplers) {
            anim.start = first ? s.times.front() : std::min(anim.start, double(s.times.front()));
            anim.end = first ? s.times.back() : std::max(anim.end, double(s.times.back()));
            first = false;
        }
        out.push_back(std::move(anim));
    }
    return out;
}

AnimationSet::AnimationSet(const element& doc, std::vector<Animation> animations) : animations_(std::move(animations))
{
    std::set<std::uint32_t> animated, targeted, lit;
    for (const Animation& a : animations_)
        for (const AnimationChannel& c : a.channels) {
            if (c.property <= AnimatedProperty::Scale) animated.insert(c.target);
            if (c.property <= AnimatedProperty::Weights) targeted.insert(c.target);
            else if (c.property != AnimatedProperty::CameraYfov) lit.insert(c.target);
        }
    const std::vector<element> nodes = animated.empty() ? std::vector<element>() : json::items(doc, "nodes");
    for (std::uint32_t n : animated) rest_.emplace_back(n, node_trs(nodes, n));
    // Slots: targets ascending, so a pose lists them in order.
    node_slots_.assign(targeted.begin(), targeted.end());
    light_slots_.assign(lit.begin(), lit.end());
    const auto slot = [](const std::vector<std::uint32_t>& slots, std::uint32_t i) {
        return std::uint32_t(std::lower_bound(slots.begin(), slots.end(), i) - slots.begin());
    };
    for (const Animation& a : animations_) {
        std::vector<std::uint32_t> slots;
        slots.reserve(a.channels.size());
        for (const AnimationChannel& c : a.channels)
            slots.push_back(c.property <= AnimatedProperty::Weights ? slot(node_slots_, c.target)
                            : c.property == AnimatedProperty::CameraYfov ? 0u
                                                                          : slot(light_slots_, c.target));
        channel_slots_.push_back(std::move(slots));
    }
}

std::size_t AnimationSet::find(const std::string& name) const
{
    for (std::size_t i = 0; i < animations_.size(); ++i)
        if (animations_[i].name == name) return i;
    std::size_t index = 0;
    const auto [end, ec] = std::from_chars(name.data(), name.data() + name.size(), index);
    if (ec == std::errc() && end == name.data() + name.size() && index < animations_.size()) return index;
    std::string names;
    for (const Animation& a : animations_) names += (names.empty() ? "" : ", ") + a.name;
    throw Error("--animation " + name + ": no such animation (" + (names.empty() ? std::string("the file has none") : "animations: " + names) + ")");
}

std::pair<double, double> AnimationSet::range(const std::vector<std::size_t>& which) const
{
    std::pair<double, double> r{0.0, 0.0};
    bool first = true;
    for (std::size_t i = 0; i < animations_.size(); ++i) {
        if (!which.empty() && std::find(which.begin(), which.end(), i) == which.end()) continue;
        r.first = first ? animations_[i].start : std::min(r.first, animations_[i].start);
        r.second = first ? animations_[i].end : std::max(r.second, animations_[i].end);
        first = false;
    }
    return r;
}

ScenePose AnimationSet::pose(double t, const std::vector<std::size_t>& which) const
{
    // Dense slots (rest_'s order: ascending node index, then the weights-
    // or pointer-only targets as met), so a frame of 65,536 animated lights
    // is a pass over arrays, not a map.
    std::vector<ScenePose::Node> nodes(node_slots_.size());
    std::vector<char> node_used(node_slots_.size(), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, node_slots_.size(), 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t k = r.begin(); k != r.end(); ++k) {
            nodes[k].index = node_slots_[k];
            const auto rest =
                std::lower_bound(rest_.begin(), rest_.end(), node_slots_[k], [](const auto& e, std::uint32_t i) { return e.first < i; });
            if (rest != rest_.end() && rest->first == node_slots_[k]) nodes[k].trs = rest->second;
        }
    });
    std::vector<ScenePose::Light> lights(light_slots_.size());
    std::vector<char> light_used(light_slots_.size(), 0);
    std::map<std::uint32_t, double> yfov;
    // In file order, later animations win where two drive the same target.
    // Within one, every channel has a target of its own (read_animations):
    // they are sampled in parallel.
    for (std::size_t a = 0; a < animations_.size(); ++a) {
        if (!which.empty() && std::find(which.begin(), which.end(), a) == which.end()) continue;
        const Animation& anim = animations_[a];
        const std::vector<std::uint32_t>& slots = channel_slots_[a];
        for (const AnimationChannel& c : anim.channels) {
            if (c.property != AnimatedProperty::CameraYfov) continue;
            float y = 0;
            anim.samplers[c.sampler].sample(t, false, &y);
            yfov[c.target] = y;
        }
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, anim.channels.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
          std::vector<float> v;
          for (std::size_t ci = r.begin(); ci != r.end(); ++ci) {
            const AnimationChannel& c = anim.channels[ci];
            if (c.property == AnimatedProperty::CameraYfov) continue;
            const AnimationSampler& s = anim.samplers[c.sampler];
            v.resize(std::size_t(s.components));
            s.sample(t, c.property == AnimatedProperty::Rotation, v.data());
            const std::uint32_t slot = slots[ci];
            if (c.property <= AnimatedProperty::Weights) {
                ScenePose::Node& n = nodes[slot];
                node_used[slot] = 1;
                switch (c.property) {
                    case AnimatedProperty::Translation:
                        n.trs.translation = {v[0], v[1], v[2]};
                        n.transform = true;
                        break;
                    case AnimatedProperty::Rotation:
                        n.trs.rotation = glm::dquat(v[3], v[0], v[1], v[2]);
                        n.transform = true;
                        break;
                    case AnimatedProperty::Scale:
                        n.trs.scale = {v[0], v[1], v[2]};
                        n.transform = true;
                        break;
                    default:
                        n.weights = true;
                        n.weight_values.assign(v.begin(), v.end());
                        break;
                }
            } else {
                ScenePose::Light& l = lights[slot];
                light_used[slot] = 1;
                l.index = c.target;
                switch (c.property) {
                    case AnimatedProperty::LightColor: l.color = glm::dvec3(v[0], v[1], v[2]); break;
                    case AnimatedProperty::LightIntensity: l.intensity = v[0]; break;
                    case AnimatedProperty::LightRange: l.range = v[0]; break;
                    case AnimatedProperty::SpotInner: l.inner_cone = v[0]; break;
                    default: l.outer_cone = v[0]; break;
                }
            }
          }
        });
    }
    ScenePose pose;
    pose.nodes.reserve(nodes.size());
    for (std::size_t k = 0; k < nodes.size(); ++k)
        if (node_used[k]) pose.nodes.push_back(std::move(nodes[k]));
    for (std::size_t k = 0; k < lights.size(); ++k)
        if (light_used[k]) pose.lights.push_back(lights[k]);
    for (const auto& [i, y] : yfov) pose.camera_yfov.emplace_back(i, y);
    return pose;
}

void apply_pose(const ScenePose& pose, GltfNodes& nodes)
{
    for (const ScenePose::Node& n : pose.nodes) {
        GltfNode& node = nodes.nodes[n.index];
        if (n.transform) node.local = n.trs.matrix();  // a weights-only node keeps its matrix or TRS as read
        if (n.weights) node.weights.assign(n.weight_values.begin(), n.weight_values.end());
    }
    for (const ScenePose::Light& l : pose.lights) {
        GltfLight& light = nodes.lights[l.index];
        // A cubic spline may overshoot below zero between keys that are not:
        // colour, intensity and range are clamped there (cone angles are
        // checked as read).
        if (l.color) {
            light.color = glm::max(*l.color, glm::dvec3(0.0));
            light.colors = 3;
        }
        if (l.intensity) light.intensity = std::max(*l.intensity, 0.0);
        if (l.range) light.range = std::max(*l.range, 1e-9);  // 0 would mean no range: infinite reach
        if (l.inner_cone) light.inner_cone = *l.inner_cone;
        if (l.outer_cone) light.outer_cone = *l.outer_cone;
    }
}

}  // namespace hbig

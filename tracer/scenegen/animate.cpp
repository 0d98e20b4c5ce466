// Animating a scene for shots (`hbig scene animate`): its point lights drift
// on smooth closed paths, its decals slide in their planes, new spot lights
// sweep from above, its camera dollies and pans, all as one ordinary glTF animation ("shot") that any
// glTF reader plays.
#include "scene/decal.h"
#include "scenegen/mesh_builder.h"
#include "scenegen/scenes.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

namespace hbig {
namespace {

constexpr double kTau = 2.0 * std::numbers::pi;

/// Appends animation data to the model's buffer 0 under one buffer view.
class AnimationData {
public:
    explicit AnimationData(tinygltf::Model& m) : m_(m)
    {
        if (m_.buffers.empty()) m_.buffers.emplace_back();
        std::vector<unsigned char>& data = m_.buffers[0].data;
        data.resize((data.size() + 3) & ~std::size_t(3), 0);  // floats aligned
        start_ = data.size();
    }
    /// An accessor of values (type SCALAR, VEC3 or VEC4); min and max for SCALAR (key times need them).
    int add(const std::vector<float>& values, int type)
    {
        std::vector<unsigned char>& data = m_.buffers[0].data;
        const std::size_t offset = data.size() - start_;
        data.resize(data.size() + values.size() * 4);
        std::memcpy(data.data() + start_ + offset, values.data(), values.size() * 4);
        tinygltf::Accessor a;
        a.byteOffset = offset;
        a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        a.type = type;
        const int components = type == TINYGLTF_TYPE_SCALAR ? 1 : type == TINYGLTF_TYPE_VEC3 ? 3 : 4;
        a.count = values.size() / std::size_t(components);
        if (type == TINYGLTF_TYPE_SCALAR) {
            a.minValues = {*std::min_element(values.begin(), values.end())};
            a.maxValues = {*std::max_element(values.begin(), values.end())};
        }
        accessors_.push_back(std::move(a));
        return int(m_.accessors.size() + accessors_.size() - 1);
    }
    /// Writes the view and the accessors into the model.
    void finish()
    {
        tinygltf::BufferView v;
        v.buffer = 0;
        v.byteOffset = start_;
        v.byteLength = m_.buffers[0].data.size() - start_;
        m_.bufferViews.push_back(v);
        for (tinygltf::Accessor& a : accessors_) {
            a.bufferView = int(m_.bufferViews.size() - 1);
            m_.accessors.push_back(std::move(a));
        }

    }

private:
    tinygltf::Model& m_;
    std::size_t start_ = 0;
    std::vector<tinygltf::Accessor> accessors_;
};

void add_channel(tinygltf::Animation& a, int input, int output, const char* interpolation, int node, const char* path)
{
    tinygltf::AnimationSampler s;
    s.input = input;
    s.output = output;
    s.interpolation = interpolation;
    a.samplers.push_back(s);
    tinygltf::AnimationChannel c;
    c.sampler = int(a.samplers.size() - 1);
    c.target_node = node;
    c.target_path = path;
    a.channels.push_back(c);
}

int light_of(const tinygltf::Node& n)
{
    const auto it = n.extensions.find("KHR_lights_punctual");
    if (it == n.extensions.end() || !it->second.Has("light")) return -1;
    return it->second.Get("light").GetNumberAsInt();
}

}  // namespace

std::size_t animate_scene(tinygltf::Model& model, const Scene& scene, const ShotOptions& o)
{
    if (!(o.seconds > 0.0f)) throw SceneError("animate: the shot must last more than 0 s");
    std::mt19937_64 rng(o.seed);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const Box& b = scene.bounds;
    const glm::dvec3 lo(b.lo.x, b.lo.y, b.lo.z), hi(b.hi.x, b.hi.y, b.hi.z);
    // Spots first (new nodes, animated below with the rest): high in the
    // scene, pointing down, spread along its longest horizontal axis.
    for (std::uint32_t i = 0; i < o.spots; ++i) {
        const glm::vec3 p(float(lo.x + (hi.x - lo.x) * (0.1 + 0.8 * u01(rng))), float(lo.y + (hi.y - lo.y) * (0.75 + 0.1 * u01(rng))),
                          float(lo.z + (hi.z - lo.z) * (0.2 + 0.6 * u01(rng))));
        add_spot_light(model, "spot" + std::to_string(i), p, {0, -1, 0}, hue_color(float(u01(rng)), 0.3f), o.spot_intensity, 0.22f, 0.32f);
    }
    AnimationData data(model);
    tinygltf::Animation anim;
    anim.name = "shot";
    const double T = o.seconds;
    // Key times: the lights' paths every 0.5 s (CUBICSPLINE), the spots'
    // sweeps every 0.25 s (LINEAR slerp), the camera's ends (CUBICSPLINE
    // with zero tangents: eased in and out).
    const auto times = [&](double step) {
        const int keys = std::max(2, int(std::ceil(T / step)) + 1);
        std::vector<float> t(static_cast<std::size_t>(keys));
        for (int k = 0; k < keys; ++k) t[std::size_t(k)] = float(T * double(k) / double(keys - 1));
        return t;
    };
    const std::vector<float> path_times = times(0.5), sweep_times = times(0.25);
    const int path_input = data.add(path_times, TINYGLTF_TYPE_SCALAR);
    const int sweep_input = data.add(sweep_times, TINYGLTF_TYPE_SCALAR);
    std::size_t lights = 0, spots = 0;
    for (std::size_t n = 0; n < model.nodes.size(); ++n) {
        tinygltf::Node& node = model.nodes[n];
        const int l = light_of(node);
        if (l < 0 || std::size_t(l) >= model.lights.size() || !node.matrix.empty()) continue;
        const glm::dvec3 p0 = node.translation.size() == 3 ? glm::dvec3(node.translation[0], node.translation[1], node.translation[2])
                                                           : glm::dvec3(0.0);
        if (model.lights[std::size_t(l)].type == "point") {
            // A closed loop: p0 + A (sin(w1 t + f1), 0.4 sin(w2 t + f2), sin(w3 t + f3)),
            // whole turns in the shot (w = 2 pi k / T), tangents its derivative.
            int k[3];
            double f[3];
            for (int a = 0; a < 3; ++a) {
                k[a] = 1 + int(u01(rng) * 2.0);
                f[a] = kTau * u01(rng);
            }
            const double amp[3] = {o.drift, 0.4 * o.drift, o.drift};
            std::vector<float> v;
            v.reserve(path_times.size() * 9);
            for (float t : path_times) {
                glm::dvec3 pos, vel;
                for (int a = 0; a < 3; ++a) {
                    const double w = kTau * k[a] / T;
                    pos[a] = p0[a] + amp[a] * (std::sin(w * t + f[a]) - std::sin(f[a]));  // starts at p0
                    vel[a] = amp[a] * w * std::cos(w * t + f[a]);
                }
                for (const glm::dvec3& x : {vel, pos, vel})
                    for (int a = 0; a < 3; ++a) v.push_back(float(x[a]));
            }
            add_channel(anim, path_input, data.add(v, TINYGLTF_TYPE_VEC3), "CUBICSPLINE", int(n), "translation");
            ++lights;
        } else if (model.lights[std::size_t(l)].type == "spot") {
            // A sweep about a horizontal axis: +-o.sweep radians, one or two swings a shot.
            const glm::dquat q0 = node.rotation.size() == 4 ? glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2])
                                                            : glm::dquat(1.0, 0.0, 0.0, 0.0);
            const double heading = kTau * u01(rng), phase = kTau * u01(rng);
            const int swings = 1 + int(u01(rng) * 2.0);
            const glm::dvec3 axis(std::cos(heading), 0.0, std::sin(heading));
            std::vector<float> v;
            for (float t : sweep_times) {
                const double angle = o.sweep * (std::sin(kTau * swings * t / T + phase) - std::sin(phase));
                const glm::dquat q = glm::normalize(glm::angleAxis(angle, axis) * q0);
                v.insert(v.end(), {float(q.x), float(q.y), float(q.z), float(q.w)});
            }
            add_channel(anim, sweep_input, data.add(v, TINYGLTF_TYPE_VEC4), "LINEAR", int(n), "rotation");
            ++spots;
        }
    }
    // Decals slide in their own plane (local x and y) on closed paths. A
    // decal node written with a matrix (hbig scene scatter's) is turned into
    // translation, rotation and scale first: glTF animates no matrix node.
    std::size_t decals = 0;
    for (std::size_t n = 0; n < model.nodes.size() && o.decal_drift > 0.0f; ++n) {
        tinygltf::Node& node = model.nodes[n];
        if (node.extensions.find(kDecalExtension) == node.extensions.end()) continue;
        if (node.matrix.size() == 16) {
            glm::dmat4 m;
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r) m[c][r] = node.matrix[std::size_t(4 * c + r)];
            glm::dvec3 scale(glm::length(glm::dvec3(m[0])), glm::length(glm::dvec3(m[1])), glm::length(glm::dvec3(m[2])));
            if (!(scale.x > 0 && scale.y > 0 && scale.z > 0)) continue;
            glm::dmat3 r = glm::dmat3(glm::dvec3(m[0]) / scale.x, glm::dvec3(m[1]) / scale.y, glm::dvec3(m[2]) / scale.z);
            if (glm::determinant(r) < 0) {  // a mirroring frame: the flip goes into the scale
                r[2] = -r[2];
                scale.z = -scale.z;
            }
            const glm::dquat q = glm::normalize(glm::quat_cast(r));
            node.matrix.clear();
            node.translation = {m[3].x, m[3].y, m[3].z};
            node.rotation = {q.x, q.y, q.z, q.w};
            node.scale = {scale.x, scale.y, scale.z};
        }
        if (node.translation.size() != 3) node.translation = {0.0, 0.0, 0.0};
        const glm::dvec3 p0(node.translation[0], node.translation[1], node.translation[2]);
        const glm::dquat q = node.rotation.size() == 4 ? glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2])
                                                       : glm::dquat(1.0, 0.0, 0.0, 0.0);
        const glm::dvec3 ax = q * glm::dvec3(1.0, 0.0, 0.0), ay = q * glm::dvec3(0.0, 1.0, 0.0);
        const int kx = 1 + int(u01(rng) * 2.0), ky = 1 + int(u01(rng) * 2.0);
        const double fx = kTau * u01(rng), fy = kTau * u01(rng), wx = kTau * kx / T, wy = kTau * ky / T;
        std::vector<float> v;
        v.reserve(path_times.size() * 9);
        for (float t : path_times) {
            const glm::dvec3 pos =
                p0 + double(o.decal_drift) * ((std::sin(wx * t + fx) - std::sin(fx)) * ax + (std::sin(wy * t + fy) - std::sin(fy)) * ay);
            const glm::dvec3 vel = double(o.decal_drift) * (wx * std::cos(wx * t + fx) * ax + wy * std::cos(wy * t + fy) * ay);
            for (const glm::dvec3& x : {vel, pos, vel})
                for (int a = 0; a < 3; ++a) v.push_back(float(x[a]));
        }
        add_channel(anim, path_input, data.add(v, TINYGLTF_TYPE_VEC3), "CUBICSPLINE", int(n), "translation");
        ++decals;
    }
    // The camera: dolly o.dolly metres along its horizontal view, pan o.pan radians about up.
    for (std::size_t n = 0; n < model.nodes.size(); ++n) {
        tinygltf::Node& node = model.nodes[n];
        if (node.camera < 0 || !node.matrix.empty() || (o.dolly == 0.0f && o.pan == 0.0f)) continue;
        const glm::dvec3 p0 = node.translation.size() == 3 ? glm::dvec3(node.translation[0], node.translation[1], node.translation[2])
                                                           : glm::dvec3(0.0);
        const glm::dquat q0 = node.rotation.size() == 4 ? glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2])
                                                        : glm::dquat(1.0, 0.0, 0.0, 0.0);
        glm::dvec3 forward = q0 * glm::dvec3(0.0, 0.0, -1.0);
        forward.y = 0.0;
        forward = glm::length(forward) > 0 ? glm::normalize(forward) : glm::dvec3(1.0, 0.0, 0.0);
        const glm::dvec3 p1 = p0 + forward * double(o.dolly);
        const glm::dquat q1 = glm::normalize(glm::angleAxis(double(o.pan), glm::dvec3(0.0, 1.0, 0.0)) * q0);
        const int ends = data.add({0.0f, float(T)}, TINYGLTF_TYPE_SCALAR);
        std::vector<float> tv, rv;
        for (const glm::dvec3& p : {p0, p1}) tv.insert(tv.end(), {0, 0, 0, float(p.x), float(p.y), float(p.z), 0, 0, 0});
        for (const glm::dquat& q : {q0, q1}) rv.insert(rv.end(), {0, 0, 0, 0, float(q.x), float(q.y), float(q.z), float(q.w), 0, 0, 0, 0});
        add_channel(anim, ends, data.add(tv, TINYGLTF_TYPE_VEC3), "CUBICSPLINE", int(n), "translation");
        add_channel(anim, ends, data.add(rv, TINYGLTF_TYPE_VEC4), "CUBICSPLINE", int(n), "rotation");
        break;  // the first camera, the one rendered by default
    }
    data.finish();
    if (!anim.channels.empty()) model.animations.push_back(std::move(anim));
    return lights + spots + decals;
}

}  // namespace hbig

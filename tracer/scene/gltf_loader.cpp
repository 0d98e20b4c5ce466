#include "scene/gltf_loader.h"

#include "scene/gltf_accessor.h"
#include "scene/gltf_animation.h"
#include "scene/gltf_model.h"
#include "scene/gltf_nodes.h"
#include "scene/gltf_validate.h"
#include "scene/tangents.h"
#include "scene/texture_transform.h"

#include "scene/decal_gltf.h"
#include "util/prefault.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <unistd.h>
#include <set>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace hbig {
namespace {

std::string at(const char* array, std::size_t i) { return std::string(array) + "[" + std::to_string(i) + "]"; }

/// Meshes instanced by many nodes could ask for unbounded memory: the
/// flattened scene is refused beyond this many triangles (about 10 GiB).
constexpr std::uint64_t kMaxTriangles = std::uint64_t(1) << 28;

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// " is not finite" or " is beyond +-1e18 (...)" for a vector admissible() refused.
std::string beyond(glm::vec3 v)
{
    if (!finite(v)) return " is not finite";
    char buf[160];
    std::snprintf(buf, sizeof buf, " (%g, %g, %g) is beyond +-%g, the coordinates hbig admits (Embree traces within +-1.8e18)",
                  double(v.x), double(v.y), double(v.z), double(kMaxCoordinate));
    return buf;
}

float srgb_to_linear(float c)
{
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

/// Turns the validated model into a Scene.
class Converter {
public:
    /// yfov: animated cameras' (camera, yfov), ascending; the file's elsewhere.
    /// without_meshes: no mesh is read (the scene's meshes stay empty, its
    /// bounds the default), for a pose that moves no geometry.
    Converter(const tinygltf::Model& m, const GltfNodes& t, Scene& scene, const std::vector<std::pair<std::uint32_t, double>>* yfov = nullptr,
              bool without_meshes = false)
        : m_(m),
          t_(t),
          s_(scene),
          per_watt_(scene.light_units == LightUnits::Photometric ? kLumensPerWatt : 1.0),
          yfov_(yfov),
          without_meshes_(without_meshes)
    {
    }

    void run()
    {
        for (std::size_t i = 0; i < m_.materials.size(); ++i) s_.materials.push_back(material(i));
        default_material_ = std::uint32_t(s_.materials.size());
        s_.materials.push_back(Material{});
        for (std::size_t i = 0; i < t_.lights.size(); ++i) check_light(i);
        std::vector<int> roots;
        if (!t_.scenes.empty()) {
            roots = t_.scenes[std::size_t(std::max(0, m_.defaultScene))];
        } else {
            std::vector<bool> child(t_.nodes.size(), false);
            for (const GltfNode& n : t_.nodes)
                for (int c : n.children) child[std::size_t(c)] = true;
            for (std::size_t i = 0; i < t_.nodes.size(); ++i)
                if (!child[i]) roots.push_back(int(i));
        }
        world_transforms();
        if (!without_meshes_) check_flattened_size(roots);
        reserve_prefaulted(s_.lights, t_.lights.size());  // as many as defined, usually
        // Iterative walk: node trees were validated (no cycles, one parent).
        std::vector<int> stack(roots.rbegin(), roots.rend());
        while (!stack.empty()) {
            const int index = stack.back();
            stack.pop_back();
            const GltfNode& n = t_.nodes[std::size_t(index)];
            visit(std::size_t(index), n, world_[std::size_t(index)]);
            for (auto it = n.children.rbegin(); it != n.children.rend(); ++it) stack.push_back(*it);
        }
        decals();
        if (!without_meshes_) bounds();
    }

private:
    /// Counts the flattened scene's triangles (every instance) before any
    /// mesh is read, so a mesh instanced past the budget is refused without
    /// first filling memory: at most kMaxTriangles, and what this machine's
    /// memory holds at kBytesPerTriangle (vertices, indices, Embree's BVH).
    void check_flattened_size(const std::vector<int>& roots) const
    {
        constexpr double kBytesPerTriangle = 128;
        std::vector<std::uint64_t> per_mesh(m_.meshes.size(), 0);
        for (std::size_t i = 0; i < m_.meshes.size(); ++i)
            for (const tinygltf::Primitive& prim : m_.meshes[i].primitives) {
                const int mode = prim.mode == -1 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
                const auto pos = prim.attributes.find("POSITION");
                if (pos == prim.attributes.end()) continue;
                const std::uint64_t count = prim.indices >= 0 ? m_.accessors[std::size_t(prim.indices)].count
                                                              : m_.accessors[std::size_t(pos->second)].count;
                per_mesh[i] += mode == TINYGLTF_MODE_TRIANGLES ? count / 3
                               : (mode == TINYGLTF_MODE_TRIANGLE_STRIP || mode == TINYGLTF_MODE_TRIANGLE_FAN) && count > 2 ? count - 2
                                                                                                                          : 0;
            }
        const double memory = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
        const std::uint64_t limit =
            memory > 0 ? std::min<std::uint64_t>(kMaxTriangles, std::uint64_t(memory / kBytesPerTriangle)) : kMaxTriangles;
        std::uint64_t total = 0;
        std::vector<int> stack(roots.begin(), roots.end());
        while (!stack.empty()) {
            const GltfNode& n = t_.nodes[std::size_t(stack.back())];
            stack.pop_back();
            if (n.mesh >= 0) total += per_mesh[std::size_t(n.mesh)];
            if (total > limit)
                fail("nodes", "the scene would flatten to more than " + std::to_string(limit) + " triangles (at most " +
                                  std::to_string(kMaxTriangles) + ", and what this machine's memory holds at " +
                                  std::to_string(int(kBytesPerTriangle)) + " bytes a triangle)");
            stack.insert(stack.end(), n.children.begin(), n.children.end());
        }
    }

    /// world_[i]: node i's default-pose world transform, for every node
    /// (skins need their joints' whether or not the scene draws them).
    /// Each root's tree in a task of its own: the trees are disjoint (the
    /// validator refused a node with two parents, and cycles).
    void world_transforms()
    {
        std::vector<bool> child(t_.nodes.size(), false);
        for (const GltfNode& n : t_.nodes)
            for (int c : n.children) child[std::size_t(c)] = true;
        std::vector<std::size_t> roots;
        for (std::size_t i = 0; i < t_.nodes.size(); ++i)
            if (!child[i]) roots.push_back(i);
        reserve_prefaulted(world_, t_.nodes.size());
        world_.resize(t_.nodes.size());
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, roots.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
            std::vector<std::size_t> stack;
            for (std::size_t k = r.begin(); k != r.end(); ++k) {
                // A root's world is its local transform; a child's, its
                // parent's times its own (set when the parent is).
                const std::size_t root = roots[k];
                world_[root] = glm::dmat4(1.0) * t_.nodes[root].local;  // as every world, a product (exactly so, signed zeros too)
                stack.assign(1, root);
                while (!stack.empty()) {
                    const std::size_t index = stack.back();
                    stack.pop_back();
                    for (int c : t_.nodes[index].children) {
                        world_[std::size_t(c)] = world_[index] * t_.nodes[std::size_t(c)].local;
                        stack.push_back(std::size_t(c));
                    }
                }
            }
        });
    }

    [[noreturn]] void fail(const std::string& path, const std::string& what) const
    {
        throw SceneError(s_.source + ": " + path + ": " + what);
    }
    void warn(const std::string& path, const std::string& what) { s_.warnings.push_back(s_.source + ": " + path + ": " + what); }

    void visit(std::size_t index, const GltfNode& n, const glm::dmat4& world)
    {
        if (n.mesh >= 0 && !without_meshes_) mesh(index, n, world);
        if (n.camera >= 0) camera(index, n, world);
        if (n.light >= 0) light(index, n.light, world);
        if (n.decal) decal_nodes_.push_back(std::uint32_t(index));
    }

    /// The HBIG_decal nodes, in the order the walk met them: read in
    /// parallel straight into Scene::decals, then, in that order, the
    /// invalid ones skipped with a warning naming the node, the textures
    /// registered (their order is the scene's) and the valid ones packed.
    void decals()
    {
        const std::size_t count = decal_nodes_.size();
        if (count == 0) return;
        struct Read {
            int texture = -1, tex_coord = 0;
            bool ok = false;
            std::string why;
        };
        std::vector<Read> read(count);
        s_.decals.resize(count);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                const std::size_t node = decal_nodes_[i];
                const GltfNode& n = t_.nodes[node];
                std::optional<DecalDesc> d = read_decal(m_, *n.decal, node, n.name, world_[node], &read[i].why);
                if (!d) continue;
                read[i] = {d->texture, d->tex_coord, true, {}};
                s_.decals[i] = std::move(d->decal);
            }
        });
        std::size_t kept = 0;
        for (std::size_t i = 0; i < count; ++i) {
            // The path is spelled only for a warning: a scene may have a million decals.
            const std::size_t node = decal_nodes_[i];
            const auto path = [&] { return at("nodes", node) + ".extensions." + kDecalExtension; };
            const Read& d = read[i];
            if (!d.ok) {
                const std::string_view name = t_.nodes[node].name;
                warn(path(), d.why + "; decal '" + (name.empty() ? at("nodes", node) : std::string(name)) + "' skipped");
                continue;
            }
            if (d.texture >= 0 && d.tex_coord != 0)
                warn(path() + ".baseColorTexture", "texCoord " + std::to_string(d.tex_coord) + " ignored (a decal projects its own UV)");
            Decal& decal = s_.decals[i];
            decal.base_color_texture = d.texture >= 0 ? texture(d.texture, true) : -1;
            if (kept != i) s_.decals[kept] = std::move(decal);
            ++kept;
        }
        s_.decals.resize(kept);
    }

    // --- accessors -------------------------------------------------------

    /// Component types an attribute may have (KHR_mesh_quantization's table;
    /// the N kinds are normalized).
    enum Kind : unsigned {
        kFloat = 1, kByte = 2, kByteN = 4, kUbyte = 8, kUbyteN = 16, kShort = 32, kShortN = 64, kUshort = 128, kUshortN = 256,
    };
    static constexpr unsigned kQuantized = kFloat | kByte | kByteN | kUbyte | kUbyteN | kShort | kShortN | kUshort | kUshortN;
    static constexpr unsigned kUnitVector = kFloat | kByteN | kShortN;

    static unsigned kind(const tinygltf::Accessor& a)
    {
        const bool n = a.normalized;
        switch (a.componentType) {
            case TINYGLTF_COMPONENT_TYPE_FLOAT: return kFloat;
            case TINYGLTF_COMPONENT_TYPE_BYTE: return n ? kByteN : kByte;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return n ? kUbyteN : kUbyte;
            case TINYGLTF_COMPONENT_TYPE_SHORT: return n ? kShortN : kShort;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return n ? kUshortN : kUshort;
            default: return 0;
        }
    }

    static std::string kind_names(unsigned kinds)
    {
        static const char* names[] = {"FLOAT", "BYTE", "normalized BYTE", "UNSIGNED_BYTE", "normalized UNSIGNED_BYTE", "SHORT",
                                      "normalized SHORT", "UNSIGNED_SHORT", "normalized UNSIGNED_SHORT"};  // Kind's bits in order
        std::string out;
        for (unsigned b = 0; b < 9; ++b)
            if (kinds & (1u << b)) out += (out.empty() ? "" : ", ") + std::string(names[b]);
        return out;
    }

    /// Refuses accessor i unless it is of type (components per element) n
    /// (or n2, where n2 != 0) and one of kinds.
    const tinygltf::Accessor& check(int i, int n, unsigned kinds, const std::string& path, int n2 = 0) const
    {
        const tinygltf::Accessor& a = m_.accessors[std::size_t(i)];
        const int c = accessor_components(a);
        const bool vec = a.type == TINYGLTF_TYPE_SCALAR || a.type == TINYGLTF_TYPE_VEC2 || a.type == TINYGLTF_TYPE_VEC3 ||
                         a.type == TINYGLTF_TYPE_VEC4;
        const auto name = [](int k) { return k == 1 ? std::string("SCALAR") : "VEC" + std::to_string(k); };
        if (!vec || (c != n && c != n2) || !(kind(a) & kinds))
            fail(path, "must be " + name(n) + (n2 ? " or " + name(n2) : "") + " of " + kind_names(kinds) +
                           (kinds & ~(kFloat | kUbyteN | kUshortN) ? " (KHR_mesh_quantization)" : ""));
        return a;
    }

    /// Accessor i, checked as check() does, as vectors of N floats (an
    /// accessor of fewer components fills the rest with fill's); every
    /// component finite.
    template <int N>
    std::vector<glm::vec<N, float>> read_vecs(int i, unsigned kinds, const std::string& path, int n = N, glm::vec<N, float> fill = {}) const
    {
        const tinygltf::Accessor& a = check(i, N, kinds, path, n == N ? 0 : n);
        const std::vector<float> v = read_accessor_floats(m_, a);
        const std::size_t c = std::size_t(accessor_components(a));
        std::vector<glm::vec<N, float>> out(a.count, fill);
        for (std::size_t k = 0; k < a.count; ++k)
            for (std::size_t j = 0; j < c; ++j) {
                out[k][int(j)] = v[k * c + j];
                if (!std::isfinite(v[k * c + j])) fail(path, "element " + std::to_string(k) + " is not finite");
            }
        return out;
    }

    /// TANGENT: VEC4, finite, w = +-1 (stored exactly as +-1).
    std::vector<glm::vec4> read_tangents(int i, const std::string& path) const
    {
        std::vector<glm::vec4> out = read_vecs<4>(i, kUnitVector, path);
        for (std::size_t k = 0; k < out.size(); ++k) {
            // Exporters write w exactly; 1e-3 forgives a float round trip.
            if (!(std::fabs(std::fabs(out[k].w) - 1.0f) <= 1e-3f))
                fail(path, "element " + std::to_string(k) + " has w = " + std::to_string(out[k].w) + " (must be 1 or -1)");
            out[k].w = out[k].w < 0.0f ? -1.0f : 1.0f;
        }
        return out;
    }

    /// Indices (SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT) or
    /// JOINTS_n (VEC4 of UNSIGNED_BYTE or UNSIGNED_SHORT), each below limit.
    std::vector<std::uint32_t> read_uints(int i, std::size_t limit, bool joints, const std::string& path) const
    {
        const tinygltf::Accessor& a = m_.accessors[std::size_t(i)];
        const int ct = a.componentType;
        if (a.type != (joints ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_SCALAR)) fail(path, joints ? "must be VEC4" : "must be SCALAR");
        if (!(ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
              (!joints && ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) ||
            (joints && a.normalized))
            fail(path, joints ? "must be UNSIGNED_BYTE or UNSIGNED_SHORT, not normalized" : "must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
        std::vector<std::uint32_t> out = read_accessor_uints(m_, a);
        for (std::size_t k = 0; k < out.size(); ++k)
            if (out[k] >= limit)
                fail(path, (joints ? "joint " : "index ") + std::to_string(out[k]) + " at element " + std::to_string(joints ? k / 4 : k) +
                               " is out of range (" + std::to_string(limit) + (joints ? " joints)" : " vertices)"));
        return out;
    }

    // --- meshes ----------------------------------------------------------

    /// Triangles of a TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN index list,
    /// with glTF 3.7.2.1's winding; strips and fans drop degenerate ones.
    std::vector<glm::uvec3> triangles_of(const std::vector<std::uint32_t>& idx, int mode, const std::string& path) const
    {
        std::vector<glm::uvec3> out;
        if (mode == TINYGLTF_MODE_TRIANGLES) {
            if (idx.size() % 3 != 0) fail(path, std::to_string(idx.size()) + " indices is not a whole number of triangles");
            for (std::size_t k = 0; k < idx.size(); k += 3) out.emplace_back(idx[k], idx[k + 1], idx[k + 2]);
            return out;
        }
        for (std::size_t i = 0; i + 2 < idx.size(); ++i) {
            const glm::uvec3 t = mode == TINYGLTF_MODE_TRIANGLE_FAN ? glm::uvec3(idx[i + 1], idx[i + 2], idx[0])
                                 : i % 2 == 0                        ? glm::uvec3(idx[i], idx[i + 1], idx[i + 2])
                                                                     : glm::uvec3(idx[i], idx[i + 2], idx[i + 1]);
            if (t.x != t.y && t.y != t.z && t.z != t.x) out.push_back(t);
        }
        return out;
    }

    /// Adds the morph targets' POSITION, NORMAL and TANGENT deltas times
    /// weights (validated: one per target) to the primitive's attributes.
    void morph(const tinygltf::Primitive& prim, const std::vector<double>& weights, TriangleMesh& out, std::vector<glm::vec4>& tangents,
               const std::string& path)
    {
        for (std::size_t t = 0; t < prim.targets.size(); ++t) {
            const float w = t < weights.size() ? float(weights[t]) : 0.0f;
            for (const auto& [attr, acc] : prim.targets[t]) {
                const std::string where = path + "." + at("targets", t) + "." + attr;
                const bool position = attr == "POSITION", normal = attr == "NORMAL", tangent = attr == "TANGENT";
                if (!position && !normal && !tangent) {
                    if (w != 0.0f) warn(where, "morph target attribute ignored (only POSITION, NORMAL and TANGENT)");
                    continue;
                }
                check(acc, 3, position ? kFloat | kByte | kByteN | kShort | kShortN : kUnitVector, where);
                if (m_.accessors[std::size_t(acc)].count != out.positions.size()) fail(where, "count differs from POSITION");
                if (w == 0.0f) continue;
                const std::vector<glm::vec3> d = read_vecs<3>(acc, kQuantized, where);
                for (std::size_t k = 0; k < d.size(); ++k) {
                    if (position) out.positions[k] += w * d[k];
                    if (normal && !out.normals.empty()) out.normals[k] += w * d[k];
                    if (tangent && !tangents.empty()) tangents[k] += glm::vec4(w * d[k], 0.0f);
                }
            }
        }
        for (const glm::vec3& v : out.positions)
            if (!finite(v)) fail(path + ".targets", "morphed vertex is not finite");
    }

    /// Per-vertex skinning matrices of a primitive drawn by a node with a
    /// skin: sum of weight * world(joint) * inverseBindMatrix over JOINTS_n
    /// and WEIGHTS_n (n = 0, and 1 where present).
    std::vector<glm::dmat4> skin_matrices(std::size_t skin_index, const tinygltf::Primitive& prim, std::size_t vertices,
                                          const std::string& path) const
    {
        const tinygltf::Skin& skin = m_.skins[skin_index];
        const std::string skin_path = at("skins", skin_index);
        std::vector<glm::dmat4> joint(skin.joints.size());
        std::vector<float> ibm;
        if (skin.inverseBindMatrices >= 0) {
            ibm = read_accessor_floats(m_, m_.accessors[std::size_t(skin.inverseBindMatrices)]);  // MAT4 of FLOAT, validated
            for (float f : ibm)
                if (!std::isfinite(f)) fail(skin_path + ".inverseBindMatrices", "not finite");
        }
        for (std::size_t j = 0; j < joint.size(); ++j)
            joint[j] = world_[std::size_t(skin.joints[j])] * (ibm.empty() ? glm::dmat4(1.0) : glm::dmat4(glm::make_mat4(&ibm[16 * j])));
        std::vector<glm::dmat4> out(vertices, glm::dmat4(0.0));
        bool any = false;
        for (const char* set : {"0", "1"}) {
            const auto js = prim.attributes.find(std::string("JOINTS_") + set);
            const auto ws = prim.attributes.find(std::string("WEIGHTS_") + set);
            if (js == prim.attributes.end() && ws == prim.attributes.end()) continue;
            const std::string jp = path + ".attributes.JOINTS_" + set, wp = path + ".attributes.WEIGHTS_" + set;
            if (js == prim.attributes.end() || ws == prim.attributes.end())
                fail(path + ".attributes", std::string("JOINTS_") + set + " and WEIGHTS_" + set + " come together");
            const std::vector<std::uint32_t> j = read_uints(js->second, joint.size(), true, jp);
            const std::vector<glm::vec4> w = read_vecs<4>(ws->second, kFloat | kUbyteN | kUshortN, wp);
            if (j.size() != 4 * vertices) fail(jp, "count differs from POSITION");
            if (w.size() != vertices) fail(wp, "count differs from POSITION");
            for (std::size_t k = 0; k < vertices; ++k)
                for (int c = 0; c < 4; ++c)
                    if (w[k][c] != 0.0f) out[k] += double(w[k][c]) * joint[j[4 * k + std::size_t(c)]];
            any = true;
        }
        if (!any) fail(path, "drawn with a skin but has no JOINTS_0 and WEIGHTS_0");
        return out;
    }

    void mesh(std::size_t node, const GltfNode& n, const glm::dmat4& world)
    {
        const std::size_t mesh_index = std::size_t(n.mesh);
        const tinygltf::Mesh& mesh = m_.meshes[mesh_index];
        // Validated: as many weights as targets, or none.
        const std::vector<double>& weights = !n.weights.empty() ? n.weights : mesh.weights;
        const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(world)));
        for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
            const tinygltf::Primitive& prim = mesh.primitives[p];
            const std::string path = at("meshes", mesh_index) + "." + at("primitives", p);
            const int mode = prim.mode == -1 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
            if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
                warn(path, "mode " + std::to_string(prim.mode) + " skipped (only triangles, strips and fans are rendered)");
                continue;
            }
            const auto pos = prim.attributes.find("POSITION");
            if (pos == prim.attributes.end()) fail(path, "no POSITION attribute");
            const std::uint64_t count = prim.indices >= 0 ? m_.accessors[std::size_t(prim.indices)].count
                                                          : m_.accessors[std::size_t(pos->second)].count;
            triangles_ += mode == TINYGLTF_MODE_TRIANGLES ? count / 3 : count > 2 ? count - 2 : 0;
            if (triangles_ > kMaxTriangles)
                fail(at("nodes", node), "the scene would flatten to more than " + std::to_string(kMaxTriangles) + " triangles");
            TriangleMesh out;
            out.path = at("nodes", node) + " " + path;
            out.positions = read_vecs<3>(pos->second, kQuantized, path + ".attributes.POSITION");
            const auto attribute = [&](const char* name) {
                const auto it = prim.attributes.find(name);
                return it == prim.attributes.end() ? -1 : it->second;
            };
            const auto same_count = [&](std::size_t size, const char* name) {
                if (size != out.positions.size()) fail(path + ".attributes." + name, "count differs from POSITION");
            };
            if (int a = attribute("NORMAL"); a >= 0) {
                out.normals = read_vecs<3>(a, kUnitVector, path + ".attributes.NORMAL");
                same_count(out.normals.size(), "NORMAL");
            }
            if (int a = attribute("TEXCOORD_0"); a >= 0) {
                out.uvs = read_vecs<2>(a, kQuantized, path + ".attributes.TEXCOORD_0");
                same_count(out.uvs.size(), "TEXCOORD_0");
            }
            if (int a = attribute("TEXCOORD_1"); a >= 0) {
                out.uvs1 = read_vecs<2>(a, kQuantized, path + ".attributes.TEXCOORD_1");
                same_count(out.uvs1.size(), "TEXCOORD_1");
            }
            if (int a = attribute("COLOR_0"); a >= 0) {
                out.colors = read_vecs<4>(a, kFloat | kUbyteN | kUshortN, path + ".attributes.COLOR_0", 3, glm::vec4(1.0f));
                same_count(out.colors.size(), "COLOR_0");
            }
            std::vector<glm::vec4> tangents;
            if (int a = attribute("TANGENT"); a >= 0) {
                tangents = read_tangents(a, path + ".attributes.TANGENT");
                same_count(tangents.size(), "TANGENT");
            }
            morph(prim, weights, out, tangents, path);
            std::vector<std::uint32_t> idx;
            if (prim.indices >= 0) {
                idx = read_uints(prim.indices, out.positions.size(), false, path + ".indices");
            } else {
                idx.resize(out.positions.size());
                for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = std::uint32_t(k);
            }
            out.triangles = triangles_of(idx, mode, path);
            if (n.skin >= 0) {
                apply_skin(out, tangents, skin_matrices(std::size_t(n.skin), prim, out.positions.size(), path), path);
            } else {
                for (glm::vec3& v : out.positions) {
                    v = glm::vec3(world * glm::dvec4(v, 1.0));
                    if (!admissible(v)) fail(at("nodes", node), "transformed vertex of " + path + beyond(v));
                }
                for (glm::vec3& nv : out.normals) {
                    const glm::dvec3 t = normal_matrix * glm::dvec3(nv);
                    const double len = glm::length(t);
                    nv = len > 0 && std::isfinite(len) ? glm::vec3(t / len) : glm::vec3(0.0f);
                }
                // Tangents transform like positions (the upper 3x3); a
                // mirroring transform flips the handedness, as it flips
                // cross(n, t) against the transformed bitangent.
                const glm::dmat3 m(world);
                out.mirrored = glm::determinant(m) < 0.0;
                const float flip = out.mirrored ? -1.0f : 1.0f;
                for (glm::vec4& t : tangents) t = glm::vec4(glm::vec3(m * glm::dvec3(glm::vec3(t))), t.w * flip);
            }
            out.material = prim.material >= 0 ? std::uint32_t(prim.material) : default_material_;
            if (const Material& mat = s_.materials[out.material]; mat.normal_texture.valid() || mat.clearcoat_normal_texture.valid())
                tangent_frames(out, std::move(tangents), path);
            if (!out.triangles.empty()) s_.meshes.push_back(std::move(out));
        }
    }

    /// Moves a primitive's vertices by their skinning matrices (the node's
    /// own transform is ignored, as glTF says): normals by the inverse
    /// transpose, tangents by the matrix.
    void apply_skin(TriangleMesh& out, std::vector<glm::vec4>& tangents, const std::vector<glm::dmat4>& m, const std::string& path) const
    {
        for (std::size_t k = 0; k < out.positions.size(); ++k) {
            glm::vec3& v = out.positions[k];
            v = glm::vec3(m[k] * glm::dvec4(v, 1.0));
            if (!admissible(v)) fail(path, "skinned vertex " + std::to_string(k) + beyond(v));
            const glm::dmat3 a(m[k]);
            if (!out.normals.empty()) {
                const glm::dvec3 t = glm::transpose(glm::inverse(a)) * glm::dvec3(out.normals[k]);
                const double len = glm::length(t);
                out.normals[k] = len > 0 && std::isfinite(len) ? glm::vec3(t / len) : glm::vec3(0.0f);
            }
            if (!tangents.empty())
                tangents[k] = glm::vec4(glm::vec3(a * glm::dvec3(glm::vec3(tangents[k]))), glm::determinant(a) < 0.0 ? -tangents[k].w : tangents[k].w);
        }
    }

    /// World-space tangents of a normal-mapped mesh (positions, normals and
    /// TANGENT's tangents already in world space): TANGENT's, else generated
    /// from the UV set the normal map reads, its texture transform applied
    /// (so the frame follows the map as it lies on the surface). TANGENT is
    /// taken as it is; with a transform that rotates or mirrors the map it no
    /// longer matches, which gets a warning.
    void tangent_frames(TriangleMesh& out, std::vector<glm::vec4> tangents, const std::string& path)
    {
        // The base's normal map, else the coat's (the extension asks both to share a UV set).
        const Material& mat = s_.materials[out.material];
        const TextureRef& map = mat.normal_texture.valid() ? mat.normal_texture : mat.clearcoat_normal_texture;
        if (mat.normal_texture.valid() && mat.clearcoat_normal_texture.valid() && mat.normal_texture.tex_coord != mat.clearcoat_normal_texture.tex_coord)
            warn(path, "clearcoatNormalTexture reads another UV set than normalTexture; the coat's map uses the base map's tangent frame");
        const std::vector<glm::vec2>& uvs = map.tex_coord == 1 ? out.uvs1 : out.uvs;
        const char* set = map.tex_coord == 1 ? "TEXCOORD_1" : "TEXCOORD_0";
        if (uvs.empty()) return warn(path, std::string("normal-mapped material but no ") + set + ": normal map ignored");
        if (tangents.empty()) {
            if (!map.has_transform) {
                out.tangents = generate_tangents(out.positions, out.normals, uvs, out.triangles);
                return;
            }
            std::vector<glm::vec2> moved(uvs.size());
            for (std::size_t k = 0; k < uvs.size(); ++k) moved[k] = map.uv(uvs[k], uvs[k]);
            out.tangents = generate_tangents(out.positions, out.normals, moved, out.triangles);
            return;
        }
        if (map.tex_coord != 0 || (map.has_transform && (map.transform[0][1] != 0.0f || map.transform[1][0] != 0.0f ||
                                                         map.transform[0][0] < 0.0f || map.transform[1][1] < 0.0f)))
            warn(path, "TANGENT is used as given although the normal map reads another UV set or is rotated or mirrored");
        for (std::size_t k = 0; k < tangents.size(); ++k) {
            const glm::vec3 t(tangents[k]);
            const glm::vec3 n = out.normals.empty() ? glm::vec3(0.0f) : out.normals[k];
            // Without vertex normals the frame is re-orthogonalized at the hit
            // against the face normal; only the length is fixed here.
            const glm::vec3 u = glm::dot(n, n) > 0.0f ? orthogonal_tangent(n, t)
                                                       : glm::length(t) > 0.0f && finite(t) ? glm::normalize(t) : glm::vec3(1, 0, 0);
            tangents[k] = glm::vec4(u, tangents[k].w);
        }
        out.tangents = std::move(tangents);
    }

    // --- materials and textures -----------------------------------------

    Material material(std::size_t i)
    {
        const tinygltf::Material& g = m_.materials[i];
        const auto& pbr = g.pbrMetallicRoughness;
        Material mat;
        for (std::size_t k = 0; k < 4 && k < pbr.baseColorFactor.size(); ++k) mat.base_color[int(k)] = float(pbr.baseColorFactor[k]);
        mat.metallic = std::clamp(float(pbr.metallicFactor), 0.0f, 1.0f);
        mat.roughness = std::clamp(float(pbr.roughnessFactor), 0.0f, 1.0f);
        for (std::size_t k = 0; k < 3 && k < g.emissiveFactor.size(); ++k) mat.emissive[int(k)] = float(g.emissiveFactor[k]);
        const std::string path = at("materials", i);
        if (auto it = g.extensions.find("KHR_materials_emissive_strength"); it != g.extensions.end())
            mat.emissive *= number(it->second, "emissiveStrength", 1.0, path + ".extensions.KHR_materials_emissive_strength");
        mat.emissive = clamp_radiance(mat.emissive, [&](const char* field) { return path + "." + field; }, "emissiveFactor");
        if (auto it = g.extensions.find("KHR_materials_specular"); it != g.extensions.end()) {
            // Types and ranges were checked on the JSON (gltf_schema.h).
            const std::string ext = path + ".extensions.KHR_materials_specular";
            mat.specular = std::clamp(number(it->second, "specularFactor", 1.0, ext), 0.0f, 1.0f);
            if (it->second.Has("specularColorFactor")) {
                const tinygltf::Value& c = it->second.Get("specularColorFactor");
                for (int k = 0; k < 3; ++k) mat.specular_color[k] = float(c.Get(k).GetNumberAsDouble());
                mat.specular_color = clamp_radiance(mat.specular_color, [&](const char* field) { return ext + "." + field; },
                                                    "specularColorFactor");
            }
            mat.specular_texture = extension_texture(it->second, "specularTexture", false, ext);
            mat.specular_color_texture = extension_texture(it->second, "specularColorTexture", true, ext);
        }
        if (auto it = g.extensions.find("KHR_materials_ior"); it != g.extensions.end())
            mat.ior = number(it->second, "ior", 1.5, path + ".extensions.KHR_materials_ior");
        mat.unlit = g.extensions.count("KHR_materials_unlit") > 0;  // an empty object (gltf_schema.cpp)
        const std::string pbr_path = path + ".pbrMetallicRoughness";
        mat.base_color_texture = texture_ref(pbr.baseColorTexture, true, pbr_path + ".baseColorTexture");
        mat.metallic_roughness_texture = texture_ref(pbr.metallicRoughnessTexture, false, pbr_path + ".metallicRoughnessTexture");
        mat.emissive_texture = texture_ref(g.emissiveTexture, true, path + ".emissiveTexture");
        mat.normal_texture = texture_ref(g.normalTexture, false, path + ".normalTexture");  // data, not colour
        mat.normal_scale = float(g.normalTexture.scale);
        layers(g, mat, path);
        // Types were checked on the JSON (gltf_schema.h); values here.
        if (g.alphaMode == "MASK") mat.alpha_mode = AlphaMode::Mask;
        else if (g.alphaMode == "BLEND") mat.alpha_mode = AlphaMode::Blend;
        else if (g.alphaMode != "OPAQUE") fail(path + ".alphaMode", "must be OPAQUE, MASK or BLEND (is '" + g.alphaMode + "')");
        if (!(g.alphaCutoff >= 0.0) || !std::isfinite(float(g.alphaCutoff))) fail(path + ".alphaCutoff", "must be a finite number >= 0");
        mat.alpha_cutoff = float(g.alphaCutoff);
        mat.double_sided = g.doubleSided;
        return mat;
    }

    /// The material extensions past metallic-roughness (types and ranges
    /// checked on the JSON, gltf_schema.cpp): transmission, volume,
    /// clearcoat, sheen, and specular-glossiness converted to
    /// metallic-roughness with KHR_materials_specular and ior 0 (F0 the
    /// specular colour, as KHR_materials_specular's conversion gives it).
    void layers(const tinygltf::Material& g, Material& mat, const std::string& path)
    {
        const auto ext = [&](const char* name) -> const tinygltf::Value* {
            const auto it = g.extensions.find(name);
            return it == g.extensions.end() ? nullptr : &it->second;
        };
        const auto color = [&](const tinygltf::Value& v, const char* key, glm::vec3& out) {
            if (!v.Has(key)) return;
            const tinygltf::Value& c = v.Get(key);
            for (int k = 0; k < 3; ++k) out[k] = float(c.Get(k).GetNumberAsDouble());
        };
        if (const tinygltf::Value* v = ext("KHR_materials_transmission")) {
            const std::string e = path + ".extensions.KHR_materials_transmission";
            mat.transmission = std::clamp(number(*v, "transmissionFactor", 0.0, e), 0.0f, 1.0f);
            mat.transmission_texture = extension_texture(*v, "transmissionTexture", false, e);
            if (!(mat.transmission > 0.0f)) mat.transmission_texture = {};
        }
        if (const tinygltf::Value* v = ext("KHR_materials_volume")) {
            const std::string e = path + ".extensions.KHR_materials_volume";
            // The thickness is a rasterizer's stand-in for the distance a ray
            // travels inside; a path tracer follows the ray, so only whether
            // it is a volume (thicknessFactor > 0) matters.
            mat.volume = number(*v, "thicknessFactor", 0.0, e) > 0.0f;
            const float distance = v->Has("attenuationDistance") ? number(*v, "attenuationDistance", 0.0, e) : INFINITY;
            glm::vec3 c(1.0f);
            color(*v, "attenuationColor", c);
            if (mat.volume && std::isfinite(distance) && distance > 0.0f)
                for (int k = 0; k < 3; ++k)
                    mat.attenuation[k] = c[k] > 0.0f ? float(-std::log(double(std::min(c[k], 1.0f))) / double(distance)) : INFINITY;
            if (v->Has("thicknessTexture") && !mat.volume)
                warn(e, "thicknessTexture ignored: thicknessFactor 0 makes the surface thin-walled");
        }
        if (const tinygltf::Value* v = ext("KHR_materials_clearcoat")) {
            const std::string e = path + ".extensions.KHR_materials_clearcoat";
            mat.clearcoat = std::clamp(number(*v, "clearcoatFactor", 0.0, e), 0.0f, 1.0f);
            mat.clearcoat_roughness = std::clamp(number(*v, "clearcoatRoughnessFactor", 0.0, e), 0.0f, 1.0f);
            mat.clearcoat_texture = extension_texture(*v, "clearcoatTexture", false, e);
            mat.clearcoat_roughness_texture = extension_texture(*v, "clearcoatRoughnessTexture", false, e);
            mat.clearcoat_normal_texture = extension_texture(*v, "clearcoatNormalTexture", false, e);
            if (v->Has("clearcoatNormalTexture") && v->Get("clearcoatNormalTexture").Has("scale"))
                mat.clearcoat_normal_scale = float(v->Get("clearcoatNormalTexture").Get("scale").GetNumberAsDouble());
            if (!(mat.clearcoat > 0.0f))  // a coat of weight 0 is none: no textures to sample, no tangents
                mat.clearcoat_texture = mat.clearcoat_roughness_texture = mat.clearcoat_normal_texture = {};
        }
        if (const tinygltf::Value* v = ext("KHR_materials_sheen")) {
            const std::string e = path + ".extensions.KHR_materials_sheen";
            color(*v, "sheenColorFactor", mat.sheen_color);
            mat.sheen_color = glm::clamp(mat.sheen_color, glm::vec3(0.0f), glm::vec3(1.0f));
            mat.sheen_roughness = std::clamp(number(*v, "sheenRoughnessFactor", 0.0, e), 0.0f, 1.0f);
            mat.sheen_color_texture = extension_texture(*v, "sheenColorTexture", true, e);
            mat.sheen_roughness_texture = extension_texture(*v, "sheenRoughnessTexture", false, e);
            if (!(glm::dot(mat.sheen_color, mat.sheen_color) > 0.0f)) mat.sheen_color_texture = mat.sheen_roughness_texture = {};
        }
        if (const tinygltf::Value* v = ext("KHR_materials_pbrSpecularGlossiness")) {
            const std::string e = path + ".extensions.KHR_materials_pbrSpecularGlossiness";
            // Diffuse as the base colour, metallic 0, roughness 1 - glossiness,
            // and the specular colour as F0 (KHR_materials_specular with
            // KHR_materials_ior 0), replacing pbrMetallicRoughness.
            mat.base_color = glm::vec4(1.0f);
            if (v->Has("diffuseFactor")) {
                const tinygltf::Value& c = v->Get("diffuseFactor");
                for (int k = 0; k < 4; ++k) mat.base_color[k] = float(c.Get(k).GetNumberAsDouble());
            }
            mat.specular_color = glm::vec3(1.0f);
            color(*v, "specularFactor", mat.specular_color);
            mat.glossiness = std::clamp(number(*v, "glossinessFactor", 1.0, e), 0.0f, 1.0f);
            mat.metallic = 0.0f;
            mat.roughness = 1.0f - mat.glossiness;
            mat.specular = 1.0f;
            mat.ior = 0.0f;
            mat.base_color_texture = extension_texture(*v, "diffuseTexture", true, e);
            mat.specular_glossiness_texture = extension_texture(*v, "specularGlossinessTexture", true, e);
            mat.metallic_roughness_texture = {};
            mat.specular_texture = {};
            mat.specular_color_texture = {};
        }
    }

    float number(const tinygltf::Value& obj, const char* key, double fallback, const std::string& path) const
    {
        if (!obj.IsObject() || !obj.Has(key)) return float(fallback);
        const tinygltf::Value& v = obj.Get(key);
        if (!v.IsNumber()) fail(path + "." + key, "must be a number");
        const float f = float(v.GetNumberAsDouble());
        if (!std::isfinite(f) || f < 0) fail(path + "." + key, "must be finite and non-negative");
        return f;
    }

    /// An extension's textureInfo `key` (a JSON value tinygltf leaves
    /// unparsed) as texture_ref reads it; none when the extension has none.
    TextureRef extension_texture(const tinygltf::Value& ext, const char* key, bool srgb, const std::string& path)
    {
        if (!ext.Has(key)) return {};
        const tinygltf::Value& v = ext.Get(key);
        tinygltf::TextureInfo info;
        info.index = v.Get("index").GetNumberAsInt();
        if (v.Has("texCoord")) info.texCoord = v.Get("texCoord").GetNumberAsInt();
        if (v.Has("extensions")) {
            const tinygltf::Value& e = v.Get("extensions");
            for (const std::string& name : e.Keys()) info.extensions[name] = e.Get(name);
        }
        if (info.index < 0 || std::size_t(info.index) >= m_.textures.size())
            fail(path + "." + key + ".index", "texture " + std::to_string(info.index) + " out of range");
        return texture_ref(info, srgb, path + "." + key);
    }

    /// A material's textureInfo (TextureInfo or NormalTextureInfo) at path:
    /// the texture, texCoord 0 or 1 (2 and up read TEXCOORD_0, with a
    /// warning) and KHR_texture_transform, whose texCoord overrides.
    template <class Info>
    TextureRef texture_ref(const Info& info, bool srgb, const std::string& path)
    {
        TextureRef ref;
        if (info.index < 0) return ref;
        ref.texture = texture(info.index, srgb);
        if (ref.texture < 0) return ref;
        int tex_coord = info.texCoord;
        if (auto it = info.extensions.find(kTextureTransformExtension); it != info.extensions.end()) {
            TextureTransformError error;
            const std::optional<TextureTransform> t = read_texture_transform(it->second, &error);
            const std::string ext = path + ".extensions." + kTextureTransformExtension;
            if (!t) fail(error.field.empty() ? ext : ext + "." + error.field, error.what);
            if (t->tex_coord >= 0) tex_coord = t->tex_coord;
            ref.has_transform = true;
            ref.transform = t->matrix();
        }
        if (tex_coord < 0) fail(path + ".texCoord", "must be a non-negative integer");
        if (tex_coord > 1) warn(path, "texCoord " + std::to_string(tex_coord) + " read as TEXCOORD_0 (only 0 and 1 are read)");
        ref.tex_coord = tex_coord == 1 ? 1 : 0;
        return ref;
    }

    /// Scene::textures index of glTF texture index decoded as sRGB or
    /// linear (shared by every use); -1 for a texture without an image.
    int texture(int index, bool srgb)
    {
        const tinygltf::Texture& t = m_.textures[std::size_t(index)];
        const int source = image_source(t);
        if (source < 0 || gltf_image_undecoded(m_.images[std::size_t(source)])) return untextured(index, t);
        const auto key = std::make_pair(index, srgb);
        if (auto it = textures_.find(key); it != textures_.end()) return it->second;
        const tinygltf::Image& im = m_.images[std::size_t(source)];
        Texture tex;
        tex.width = im.width;
        tex.height = im.height;
        tex.texels.resize(std::size_t(im.width) * std::size_t(im.height));
        const std::size_t comps = std::size_t(im.component), bytes = std::size_t(im.bits / 8);
        for (std::size_t p = 0; p < tex.texels.size(); ++p) {
            float c[4] = {0, 0, 0, 1};
            for (std::size_t k = 0; k < comps; ++k) {
                const std::size_t o = (p * comps + k) * bytes;
                c[k] = bytes == 1 ? float(im.image[o]) / 255.0f : float(im.image[o] | (im.image[o + 1] << 8)) / 65535.0f;
            }
            glm::vec4 v = comps == 1 ? glm::vec4(c[0], c[0], c[0], 1) : comps == 2 ? glm::vec4(c[0], c[0], c[0], c[1])
                                                                                   : glm::vec4(c[0], c[1], c[2], c[3]);
            if (srgb)
                for (int k = 0; k < 3; ++k) v[k] = srgb_to_linear(v[k]);
            tex.texels[p] = v;
        }
        if (t.sampler >= 0) {
            const tinygltf::Sampler& s = m_.samplers[std::size_t(t.sampler)];
            tex.wrap_s = wrap(s.wrapS);
            tex.wrap_t = wrap(s.wrapT);
            tex.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
        }
        s_.textures.push_back(std::move(tex));
        return textures_[key] = int(s_.textures.size() - 1);
    }

    /// A texture without an image stb decodes (only an image extension's
    /// source, or its source a WebP/KTX2/DDS image): one warning, no texture.
    /// The image a texture shows: EXT_texture_webp's source where the
    /// texture has one (its images are decoded; the extension says a
    /// client that reads it prefers it), else texture.source.
    int image_source(const tinygltf::Texture& t) const
    {
        if (const auto it = t.extensions.find("EXT_texture_webp"); it != t.extensions.end() && it->second.Has("source")) {
            const int s = it->second.Get("source").GetNumberAsInt();  // an image index (gltf_schema, gltf_validate)
            if (s >= 0 && std::size_t(s) < m_.images.size()) return s;
        }
        return t.source;
    }

    int untextured(int index, const tinygltf::Texture& t)
    {
        if (!untextured_.insert(index).second) return -1;
        std::string why = t.source < 0 ? "no source"
                                       : "source " + at("images", std::size_t(t.source)) + " is " + m_.images[std::size_t(t.source)].mimeType;
        for (const auto& [ext, value] : t.extensions)
            if (value.IsObject() && value.Has("source")) why += "; " + ext + " is not implemented";
        warn(at("textures", std::size_t(index)), "no image hbig can decode (" + why + "); rendered without this texture");
        return -1;
    }

    /// glTF's wrap enum; anything else is REPEAT, the default.
    static Wrap wrap(int mode)
    {
        return mode == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE     ? Wrap::ClampToEdge
               : mode == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT ? Wrap::MirroredRepeat
                                                              : Wrap::Repeat;
    }

    // --- cameras and lights ----------------------------------------------

    void camera(std::size_t node, const GltfNode& n, const glm::dmat4& world)
    {
        const tinygltf::Camera& c = m_.cameras[std::size_t(n.camera)];
        const std::string path = at("cameras", std::size_t(n.camera));
        Camera cam;
        if (c.type == "perspective") {
            double yfov = c.perspective.yfov;
            if (yfov_)
                for (const auto& [index, animated] : *yfov_)
                    if (index == std::uint32_t(n.camera)) yfov = animated;
            if (!(yfov > 0 && yfov < 3.14) || !(c.perspective.znear >= 0))
                fail(path + ".perspective", "yfov must be in (0, pi) and znear non-negative" +
                                                std::string(yfov != c.perspective.yfov ? " (animated yfov " + std::to_string(yfov) + ")" : ""));
            cam.yfov = float(yfov);
            cam.znear = float(c.perspective.znear);
        } else if (c.type == "orthographic") {
            const tinygltf::OrthographicCamera& o = c.orthographic;
            const auto usable = [](double v) { return std::isfinite(float(v)) && float(v) != 0.0f; };
            if (!usable(o.xmag)) fail(path + ".orthographic.xmag", "must be finite and nonzero");
            if (!usable(o.ymag)) fail(path + ".orthographic.ymag", "must be finite and nonzero");
            if (!(o.znear >= 0 && std::isfinite(float(o.znear)) && float(o.zfar) > float(o.znear) && std::isfinite(float(o.zfar))))
                fail(path + ".orthographic", "need 0 <= znear < zfar, both finite");
            // xmag is ignored, like a perspective camera's aspectRatio: the
            // frame's width is ymag times its aspect ratio.
            cam.projection = Projection::Orthographic;
            cam.ymag = float(o.ymag);
            cam.znear = float(o.znear);
            cam.zfar = float(o.zfar);
        } else {
            warn(path, "camera type '" + c.type + "' skipped (only perspective and orthographic cameras)");
            return;
        }
        cam.name = !c.name.empty() ? c.name : !n.name.empty() ? std::string(n.name) : at("nodes", node);
        glm::dmat4 m = world;
        for (int k = 0; k < 3; ++k) {
            const double len = glm::length(glm::dvec3(m[k]));
            if (!(len > 0) || !std::isfinite(len)) fail(at("nodes", node), "camera transform is degenerate");
            m[k] /= len;
        }
        cam.camera_to_world = glm::mat4(m);
        if (!admissible(glm::vec3(cam.camera_to_world[3]))) fail(at("nodes", node), "camera position" + beyond(glm::vec3(cam.camera_to_world[3])));
        s_.cameras.push_back(cam);
    }

    void check_light(std::size_t i) const
    {
        const GltfLight& l = t_.lights[i];
        // Paths spelled only for a message: a scene may have a million lights.
        const auto path = [&](const char* field) { return "extensions.KHR_lights_punctual." + at("lights", i) + "." + field; };
        if (l.colors != 0 && l.colors != 3) fail(path("color"), "must have 3 numbers");
        for (int k = 0; k < 3 && l.colors; ++k)
            if (!std::isfinite(float(l.color[k])) || l.color[k] < 0) fail(path("color"), "must be finite and non-negative");
        if (!std::isfinite(float(l.intensity)) || l.intensity < 0) fail(path("intensity"), "must be finite and non-negative");
        if (!std::isfinite(float(l.range)) || l.range < 0) fail(path("range"), "must be finite and positive");
        if (l.type == "spot") {
            const double in = l.inner_cone, out = l.outer_cone;
            if (!(in >= 0 && in < out && out <= 1.5707963267948966 + 1e-9))
                fail(path("spot"), "need 0 <= innerConeAngle < outerConeAngle <= pi/2");
        }
    }

    /// The node's KHR_lights_punctual light (an integer, by the schema).
    void light(std::size_t node, int index, const glm::dmat4& world)
    {
        const auto where = [&](const char* field = nullptr) {
            return at("nodes", node) + ".extensions.KHR_lights_punctual" + (field ? std::string(".") + field : std::string());
        };
        if (index < 0 || std::size_t(index) >= t_.lights.size())
            fail(where("light"), "index " + std::to_string(index) + " out of range (" + std::to_string(t_.lights.size()) + " defined)");
        const GltfLight& l = t_.lights[std::size_t(index)];
        if (l.type != "point" && l.type != "spot" && l.type != "directional") {
            warn(where(), "light type '" + std::string(l.type) + "' skipped (point, spot and directional lights only)");
            return;
        }
        glm::vec3 color(1.0f);
        if (l.colors == 3) color = glm::vec3(l.color);
        const glm::dvec3 dir = -glm::dvec3(world[2]);
        const double len = glm::length(dir);
        if (l.type == "directional") {
            DirectionalLight sun;
            sun.name = std::string(l.name);
            sun.path = at("nodes", node);
            sun.irradiance = clamp_radiance(color * radiometric(l.intensity), where, "intensity");
            if (!(len > 0) || !std::isfinite(len)) fail(at("nodes", node), "light direction is not finite");
            sun.direction = glm::vec3(dir / len);
            if (l.range > 0) warn(where(), "a directional light's range is ignored");
            s_.directional_lights.push_back(std::move(sun));
            return;
        }
        PunctualLight out;
        out.name = std::string(l.name);
        out.path = at("nodes", node);
        out.type = l.type == "spot" ? LightType::Spot : LightType::Point;
        out.intensity = clamp_radiance(color * radiometric(l.intensity), where, "intensity");
        // A range past the admitted world reaches all of it: kept finite
        // with room for the box's outward rounding.
        out.range = float(std::min(l.range, 4.0 * double(kMaxCoordinate)));
        out.position = glm::vec3(world[3]);
        if (!admissible(out.position)) fail(at("nodes", node), "light position" + beyond(out.position));
        if (!(len > 0) || !std::isfinite(len)) fail(at("nodes", node), "light direction is not finite");
        out.direction = glm::vec3(dir / len);
        if (out.type == LightType::Spot) {
            out.cos_inner = float(std::cos(l.inner_cone));
            out.cos_outer = float(std::cos(l.outer_cone));
        }
        s_.lights.push_back(std::move(out));
    }

    /// A light's intensity (checked finite and non-negative) in W/sr or
    /// W/m^2: divided in double, so a file written as x * 683 reads x
    /// exactly (scenegen's lights render as they did before the units).
    float radiometric(double intensity) const { return float(std::min(intensity / per_watt_, 1e38)); }

    /// c clamped to kMaxRadiance per channel, with one warning at path(field) when it was above.
    template <class Path>
    glm::vec3 clamp_radiance(glm::vec3 c, const Path& path, const char* field)
    {
        const float peak = std::max({c.r, c.g, c.b});
        if (!(peak > kMaxRadiance)) return c;
        warn(path(field), "radiance " + std::to_string(peak) + " clamped to " + std::to_string(kMaxRadiance) +
                       " (larger values overflow sums of samples)");
        return glm::min(c, glm::vec3(kMaxRadiance));
    }

    void bounds()
    {
        if (s_.meshes.empty()) return;
        Box b{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
        for (const TriangleMesh& m : s_.meshes)
            for (const glm::vec3& v : m.positions)
                for (int a = 0; a < 3; ++a) {
                    b.lo[a] = std::min(b.lo[a], v[a]);
                    b.hi[a] = std::max(b.hi[a], v[a]);
                }
        s_.bounds = b;
    }

    const tinygltf::Model& m_;
    const GltfNodes& t_;
    Scene& s_;
    const double per_watt_;  ///< what a file's light intensity is divided by (LightUnits)
    const std::vector<std::pair<std::uint32_t, double>>* yfov_;
    const bool without_meshes_;
    std::uint32_t default_material_ = 0;
    std::uint64_t triangles_ = 0;  ///< flattened so far (instances counted again)
    std::map<std::pair<int, bool>, int> textures_;
    std::vector<glm::dmat4> world_;  ///< every node's world transform
    std::vector<std::uint32_t> decal_nodes_;  ///< HBIG_decal nodes met by the walk, in its order
    std::set<int> untextured_;  ///< textures warned about by untextured()
};

}  // namespace

const char* light_units_name(LightUnits units) { return units == LightUnits::Photometric ? "photometric" : "radiometric"; }

std::size_t Scene::triangle_count() const
{
    std::size_t n = 0;
    for (const TriangleMesh& m : meshes) n += m.triangles.size();
    return n;
}

namespace {

/// A floored texel coordinate f reduced to an integer that names the same
/// texel under mode (and f + 1 the same as the result + 1): clamped to
/// [-1, n] for CLAMP_TO_EDGE, else taken modulo a multiple of both periods
/// (n and 2n), exactly in float, so huge and negative uvs stay integer-safe.
std::int64_t reduce_texel(float f, int n, Wrap mode)
{
    if (mode == Wrap::ClampToEdge) return std::int64_t(std::clamp(f, -1.0f, float(n)));
    return std::int64_t(std::fmod(f, float(n) * 2048.0f));
}

/// The texel index in [0, n) of a reduced coordinate i.
std::size_t wrap_texel(std::int64_t i, std::int64_t n, Wrap mode)
{
    switch (mode) {
        case Wrap::ClampToEdge: return std::size_t(std::clamp<std::int64_t>(i, 0, n - 1));
        case Wrap::MirroredRepeat: {
            const std::int64_t m = ((i % (2 * n)) + 2 * n) % (2 * n);  // [n, 2n) runs backwards
            return std::size_t(m < n ? m : 2 * n - 1 - m);
        }
        case Wrap::Repeat: break;
    }
    return std::size_t(((i % n) + n) % n);
}

}  // namespace

glm::vec4 Texture::sample(glm::vec2 uv) const
{
    const float x = uv.x * float(width) - 0.5f, y = uv.y * float(height) - 0.5f;
    if (!std::isfinite(x) || !std::isfinite(y)) return texels[0];
    const auto texel = [&](std::int64_t i, std::int64_t j) {
        return texels[wrap_texel(j, height, wrap_t) * std::size_t(width) + wrap_texel(i, width, wrap_s)];
    };
    if (nearest)
        return texel(reduce_texel(std::floor(uv.x * float(width)), width, wrap_s), reduce_texel(std::floor(uv.y * float(height)), height, wrap_t));
    const float fx = std::floor(x), fy = std::floor(y);
    const std::int64_t ix = reduce_texel(fx, width, wrap_s), iy = reduce_texel(fy, height, wrap_t);
    const float tx = x - fx, ty = y - fy;
    return glm::mix(glm::mix(texel(ix, iy), texel(ix + 1, iy), tx), glm::mix(texel(ix, iy + 1), texel(ix + 1, iy + 1), tx), ty);
}

struct GltfScene::Impl {
    std::string file;
    SceneReading reading;
    std::vector<std::string> warnings;  ///< the file's (extensions, animation pointers)
    GltfDocument doc;
    GltfNodes nodes;
    AnimationSet animations;
    /// Per node: its transform or weights move geometry (a mesh in its
    /// subtree, or a skin's joint there).
    std::vector<char> shapes_geometry;
    /// scene_at's working copy of nodes: the last pose's entries are put
    /// back from nodes before the next is applied (no copy of every node a
    /// frame). Under the mutex.
    std::mutex mutex;
    std::optional<GltfNodes> posed;
    std::vector<std::uint32_t> posed_nodes, posed_lights;
    /// A Scene with the file's name, reading and warnings, nothing converted yet.
    Scene empty_scene() const;
};

GltfScene::GltfScene(const std::filesystem::path& file, const SceneReading& reading) : impl_(std::make_unique<Impl>())
{
    Impl& d = *impl_;
    d.file = file.string();
    d.reading = reading;
    // Nodes and lights go from the document to the scene's records; no
    // tinygltf node or light is made (scene/gltf_nodes.h).
    d.doc = read_gltf_document(file, &d.warnings);
    d.nodes = read_gltf_node_table(d.doc.root);
    validate_gltf_model(d.doc.model, d.nodes, d.file);
    d.animations = AnimationSet(d.doc.root, read_animations(d.doc.root, d.doc.model, d.nodes, d.file, &d.warnings));
    if (d.animations.empty()) return;
    // A node shapes geometry when it or a descendant holds a mesh or is a
    // skin's joint: marked from those nodes up through their ancestors.
    const std::size_t n = d.nodes.nodes.size();
    std::vector<std::int64_t> parent(n, -1);
    for (std::size_t i = 0; i < n; ++i)
        for (int c : d.nodes.nodes[i].children) parent[std::size_t(c)] = std::int64_t(i);
    d.shapes_geometry.assign(n, 0);
    const auto mark = [&](std::int64_t i) {
        for (; i >= 0 && !d.shapes_geometry[std::size_t(i)]; i = parent[std::size_t(i)]) d.shapes_geometry[std::size_t(i)] = 1;
    };
    for (std::size_t i = 0; i < n; ++i)
        if (d.nodes.nodes[i].mesh >= 0) mark(std::int64_t(i));
    for (const tinygltf::Skin& skin : d.doc.model.skins)
        for (int j : skin.joints)
            if (j >= 0 && std::size_t(j) < n) mark(j);
}

bool GltfScene::moves_geometry(const std::vector<std::size_t>& which) const
{
    const Impl& d = *impl_;
    const std::vector<Animation>& all = d.animations.animations();
    for (std::size_t a = 0; a < all.size(); ++a) {
        if (!which.empty() && std::find(which.begin(), which.end(), a) == which.end()) continue;
        for (const AnimationChannel& c : all[a].channels)
            if (c.property <= AnimatedProperty::Weights && c.target < d.shapes_geometry.size() && d.shapes_geometry[c.target]) return true;
    }
    return false;
}

GltfScene::~GltfScene() = default;
GltfScene::GltfScene(GltfScene&&) noexcept = default;
GltfScene& GltfScene::operator=(GltfScene&&) noexcept = default;

const AnimationSet& GltfScene::animations() const { return impl_->animations; }
const std::string& GltfScene::file() const { return impl_->file; }

Scene GltfScene::Impl::empty_scene() const
{
    Scene scene;
    scene.source = file;
    scene.light_units = reading.light_units;
    scene.warnings = warnings;
    return scene;
}

Scene GltfScene::scene() const
{
    Scene scene = impl_->empty_scene();
    Converter(impl_->doc.model, impl_->nodes, scene).run();
    return scene;
}

Scene GltfScene::scene_at(double time, const std::vector<std::size_t>& which, bool with_meshes) const
{
    Impl& d = *impl_;
    const ScenePose pose = d.animations.pose(time, which);
    const std::lock_guard<std::mutex> lock(d.mutex);
    if (!d.posed) d.posed = d.nodes;
    GltfNodes& posed = *d.posed;
    for (const std::uint32_t i : d.posed_nodes) {
        posed.nodes[i].local = d.nodes.nodes[i].local;
        posed.nodes[i].weights = d.nodes.nodes[i].weights;
    }
    for (const std::uint32_t i : d.posed_lights) posed.lights[i] = d.nodes.lights[i];
    apply_pose(pose, posed);
    d.posed_nodes.clear();
    d.posed_lights.clear();
    for (const ScenePose::Node& n : pose.nodes) d.posed_nodes.push_back(n.index);
    for (const ScenePose::Light& l : pose.lights) d.posed_lights.push_back(l.index);
    Scene scene = d.empty_scene();
    Converter(d.doc.model, posed, scene, &pose.camera_yfov, !with_meshes).run();
    return scene;
}

Scene load_scene(const std::filesystem::path& file, const SceneReading& reading) { return GltfScene(file, reading).scene(); }

}  // namespace hbig

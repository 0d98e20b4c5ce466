#include "scene/gltf_loader.h"

#include "scene/gltf_model.h"
#include "scene/tangents.h"
#include "scene/texture_transform.h"

#include "scene/decal_gltf.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

namespace hbig {
namespace {

std::string at(const char* array, std::size_t i) { return std::string(array) + "[" + std::to_string(i) + "]"; }

/// Meshes instanced by many nodes could ask for unbounded memory: the
/// flattened scene is refused beyond this many triangles (about 10 GiB).
constexpr std::uint64_t kMaxTriangles = std::uint64_t(1) << 28;

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

glm::dmat4 local_transform(const tinygltf::Node& n)
{
    if (n.matrix.size() == 16) return glm::make_mat4(n.matrix.data());  // column-major, as glTF
    glm::dmat4 m(1.0);
    if (n.translation.size() == 3) m = glm::translate(m, glm::dvec3(n.translation[0], n.translation[1], n.translation[2]));
    if (n.rotation.size() == 4) m *= glm::mat4_cast(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]));
    if (n.scale.size() == 3) m = glm::scale(m, glm::dvec3(n.scale[0], n.scale[1], n.scale[2]));
    return m;
}

float srgb_to_linear(float c)
{
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

/// Turns the validated model into a Scene.
class Converter {
public:
    Converter(const tinygltf::Model& m, Scene& scene) : m_(m), s_(scene) {}

    void run()
    {
        for (std::size_t i = 0; i < m_.materials.size(); ++i) s_.materials.push_back(material(i));
        default_material_ = std::uint32_t(s_.materials.size());
        s_.materials.push_back(Material{});
        for (std::size_t i = 0; i < m_.lights.size(); ++i) check_light(i);
        std::vector<int> roots;
        if (!m_.scenes.empty()) {
            roots = m_.scenes[std::size_t(std::max(0, m_.defaultScene))].nodes;
        } else {
            std::vector<bool> child(m_.nodes.size(), false);
            for (const auto& n : m_.nodes)
                for (int c : n.children) child[std::size_t(c)] = true;
            for (std::size_t i = 0; i < m_.nodes.size(); ++i)
                if (!child[i]) roots.push_back(int(i));
        }
        // Iterative walk: node trees were validated (no cycles, one parent).
        std::vector<std::pair<int, glm::dmat4>> stack;
        for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, glm::dmat4(1.0));
        while (!stack.empty()) {
            auto [index, parent] = stack.back();
            stack.pop_back();
            const tinygltf::Node& n = m_.nodes[std::size_t(index)];
            const glm::dmat4 world = parent * local_transform(n);
            visit(std::size_t(index), n, world);
            for (auto it = n.children.rbegin(); it != n.children.rend(); ++it) stack.emplace_back(*it, world);
        }
        bounds();
    }

private:
    [[noreturn]] void fail(const std::string& path, const std::string& what) const
    {
        throw SceneError(s_.source + ": " + path + ": " + what);
    }
    void warn(const std::string& path, const std::string& what) { s_.warnings.push_back(s_.source + ": " + path + ": " + what); }

    void visit(std::size_t index, const tinygltf::Node& n, const glm::dmat4& world)
    {
        if (n.mesh >= 0) mesh(index, std::size_t(n.mesh), world);
        if (n.camera >= 0) camera(index, n, world);
        const auto ext = n.extensions.find("KHR_lights_punctual");
        if (ext != n.extensions.end()) light(index, ext->second, world);
        if (auto d = n.extensions.find(kDecalExtension); d != n.extensions.end()) decal(index, d->second, world);
    }

    /// An HBIG_decal node: an invalid one is skipped with a warning naming the node.
    void decal(std::size_t node, const tinygltf::Value& ext, const glm::dmat4& world)
    {
        const std::string path = at("nodes", node) + ".extensions." + kDecalExtension;
        std::string why;
        std::optional<DecalDesc> d = read_decal(m_, ext, node, world, &why);
        if (!d) return warn(path, why + "; decal '" + (m_.nodes[node].name.empty() ? at("nodes", node) : m_.nodes[node].name) + "' skipped");
        if (d->texture >= 0 && d->tex_coord != 0)
            warn(path + ".baseColorTexture", "texCoord " + std::to_string(d->tex_coord) + " ignored (a decal projects its own UV)");
        d->decal.base_color_texture = d->texture >= 0 ? texture(d->texture, true) : -1;
        s_.decals.push_back(std::move(d->decal));
    }

    // --- accessors -------------------------------------------------------

    const tinygltf::Accessor& accessor(int i, const std::string& path) const
    {
        const tinygltf::Accessor& a = m_.accessors[std::size_t(i)];
        if (a.bufferView < 0) fail(path + " (" + at("accessors", std::size_t(i)) + ")", "accessors without a bufferView are not supported");
        return a;
    }

    /// A VEC3 or VEC4 of FLOAT accessor whose every component is finite.
    template <class V>
    std::vector<V> read_finite_floats(int i, const std::string& path) const
    {
        constexpr int n = V::length();
        const tinygltf::Accessor& a = accessor(i, path);
        if (a.type != (n == 3 ? TINYGLTF_TYPE_VEC3 : TINYGLTF_TYPE_VEC4) || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
            fail(path, n == 3 ? "must be VEC3 of FLOAT" : "must be VEC4 of FLOAT");
        std::vector<V> out(a.count);
        const unsigned char* p = accessor_data(m_, a);
        const std::size_t stride = accessor_stride(m_, a);
        for (std::size_t k = 0; k < a.count; ++k) {
            std::memcpy(&out[k], p + k * stride, sizeof(V));
            for (int c = 0; c < n; ++c)
                if (!std::isfinite(out[k][c])) fail(path, "element " + std::to_string(k) + " is not finite");
        }
        return out;
    }

    std::vector<glm::vec3> read_vec3(int i, const std::string& path) const { return read_finite_floats<glm::vec3>(i, path); }

    /// TANGENT: VEC4 of FLOAT, finite, w = +-1 (stored exactly as +-1).
    std::vector<glm::vec4> read_tangents(int i, const std::string& path) const
    {
        std::vector<glm::vec4> out = read_finite_floats<glm::vec4>(i, path);
        for (std::size_t k = 0; k < out.size(); ++k) {
            // Exporters write w exactly; 1e-3 forgives a float round trip.
            if (!(std::fabs(std::fabs(out[k].w) - 1.0f) <= 1e-3f))
                fail(path, "element " + std::to_string(k) + " has w = " + std::to_string(out[k].w) + " (must be 1 or -1)");
            out[k].w = out[k].w < 0.0f ? -1.0f : 1.0f;
        }
        return out;
    }

    std::vector<glm::vec2> read_uv(int i, const std::string& path) const
    {
        const tinygltf::Accessor& a = accessor(i, path);
        if (a.type != TINYGLTF_TYPE_VEC2) fail(path, "must be VEC2");
        std::vector<glm::vec2> out(a.count);
        const unsigned char* p = accessor_data(m_, a);
        const std::size_t stride = accessor_stride(m_, a);
        for (std::size_t k = 0; k < a.count; ++k) {
            const unsigned char* e = p + k * stride;
            if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
                std::memcpy(&out[k], e, sizeof(glm::vec2));
            } else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && a.normalized) {
                out[k] = glm::vec2(e[0], e[1]) / 255.0f;
            } else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT && a.normalized) {
                std::uint16_t v[2];
                std::memcpy(v, e, sizeof(v));
                out[k] = glm::vec2(v[0], v[1]) / 65535.0f;
            } else {
                fail(path, "must be FLOAT or normalized UNSIGNED_BYTE/UNSIGNED_SHORT");
            }
            if (!std::isfinite(out[k].x) || !std::isfinite(out[k].y)) fail(path, "element " + std::to_string(k) + " is not finite");
        }
        return out;
    }

    std::vector<std::uint32_t> read_indices(int i, std::size_t vertices, const std::string& path) const
    {
        const tinygltf::Accessor& a = accessor(i, path);
        if (a.type != TINYGLTF_TYPE_SCALAR) fail(path, "must be SCALAR");
        std::vector<std::uint32_t> out(a.count);
        const unsigned char* p = accessor_data(m_, a);
        const std::size_t stride = accessor_stride(m_, a);
        for (std::size_t k = 0; k < a.count; ++k) {
            const unsigned char* e = p + k * stride;
            switch (a.componentType) {
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out[k] = e[0]; break;
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                    std::uint16_t v;
                    std::memcpy(&v, e, 2);
                    out[k] = v;
                    break;
                }
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: std::memcpy(&out[k], e, 4); break;
                default: fail(path, "must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
            }
            if (out[k] >= vertices)
                fail(path, "index " + std::to_string(out[k]) + " at element " + std::to_string(k) + " is out of range (" +
                               std::to_string(vertices) + " vertices)");
        }
        return out;
    }

    // --- meshes ----------------------------------------------------------

    void mesh(std::size_t node, std::size_t mesh_index, const glm::dmat4& world)
    {
        const tinygltf::Mesh& mesh = m_.meshes[mesh_index];
        const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(world)));
        for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
            const tinygltf::Primitive& prim = mesh.primitives[p];
            const std::string path = at("meshes", mesh_index) + "." + at("primitives", p);
            if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES) {
                warn(path, "mode " + std::to_string(prim.mode) + " skipped (only triangles are rendered)");
                continue;
            }
            const auto pos = prim.attributes.find("POSITION");
            if (pos == prim.attributes.end()) fail(path, "no POSITION attribute");
            const std::uint64_t count = prim.indices >= 0 ? m_.accessors[std::size_t(prim.indices)].count
                                                          : m_.accessors[std::size_t(pos->second)].count;
            triangles_ += count / 3;
            if (triangles_ > kMaxTriangles)
                fail(at("nodes", node), "the scene would flatten to more than " + std::to_string(kMaxTriangles) + " triangles");
            TriangleMesh out;
            out.path = at("nodes", node) + " " + path;
            out.positions = read_vec3(pos->second, path + ".attributes.POSITION");
            if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
                out.normals = read_vec3(it->second, path + ".attributes.NORMAL");
                if (out.normals.size() != out.positions.size()) fail(path + ".attributes.NORMAL", "count differs from POSITION");
            }
            if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
                out.uvs = read_uv(it->second, path + ".attributes.TEXCOORD_0");
                if (out.uvs.size() != out.positions.size()) fail(path + ".attributes.TEXCOORD_0", "count differs from POSITION");
            }
            std::vector<glm::vec4> tangents;
            if (auto it = prim.attributes.find("TANGENT"); it != prim.attributes.end()) {
                tangents = read_tangents(it->second, path + ".attributes.TANGENT");
                if (tangents.size() != out.positions.size()) fail(path + ".attributes.TANGENT", "count differs from POSITION");
            }
            std::vector<std::uint32_t> idx;
            if (prim.indices >= 0) {
                idx = read_indices(prim.indices, out.positions.size(), path + ".indices");
            } else {
                idx.resize(out.positions.size());
                for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = std::uint32_t(k);
            }
            if (idx.size() % 3 != 0) fail(path, std::to_string(idx.size()) + " indices is not a whole number of triangles");
            for (std::size_t k = 0; k < idx.size(); k += 3) out.triangles.emplace_back(idx[k], idx[k + 1], idx[k + 2]);
            for (glm::vec3& v : out.positions) {
                v = glm::vec3(world * glm::dvec4(v, 1.0));
                if (!finite(v)) fail(at("nodes", node), "transformed vertex of " + path + " is not finite");
            }
            for (glm::vec3& n : out.normals) {
                const glm::dvec3 t = normal_matrix * glm::dvec3(n);
                const double len = glm::length(t);
                n = len > 0 && std::isfinite(len) ? glm::vec3(t / len) : glm::vec3(0.0f);
            }
            out.material = prim.material >= 0 ? std::uint32_t(prim.material) : default_material_;
            if (s_.materials[out.material].normal_texture.valid()) tangent_frames(out, std::move(tangents), world, path);
            if (!out.triangles.empty()) s_.meshes.push_back(std::move(out));
        }
    }

    /// World-space tangents of a normal-mapped mesh (positions and normals
    /// already in world space): TANGENT's, else generated from the UV set
    /// the normal map reads, its texture transform applied (so the frame
    /// follows the map as it lies on the surface). TANGENT is taken as it is;
    /// with a transform that rotates or mirrors the map it no longer matches,
    /// which gets a warning.
    void tangent_frames(TriangleMesh& out, std::vector<glm::vec4> tangents, const glm::dmat4& world, const std::string& path)
    {
        const TextureRef& map = s_.materials[out.material].normal_texture;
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
        // Tangents transform like positions (the upper 3x3); a mirroring
        // transform flips the handedness, as it flips cross(n, t) against
        // the transformed bitangent.
        const glm::dmat3 m(world);
        const float flip = glm::determinant(m) < 0.0 ? -1.0f : 1.0f;
        for (std::size_t k = 0; k < tangents.size(); ++k) {
            const glm::vec3 t(m * glm::dvec3(glm::vec3(tangents[k])));
            const glm::vec3 n = out.normals.empty() ? glm::vec3(0.0f) : out.normals[k];
            // Without vertex normals the frame is re-orthogonalized at the hit
            // against the face normal; only the length is fixed here.
            const glm::vec3 u = glm::dot(n, n) > 0.0f ? orthogonal_tangent(n, t)
                                                       : glm::length(t) > 0.0f && finite(t) ? glm::normalize(t) : glm::vec3(1, 0, 0);
            tangents[k] = glm::vec4(u, tangents[k].w * flip);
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
        if (auto it = g.extensions.find("KHR_materials_specular"); it != g.extensions.end())
            mat.specular = std::clamp(number(it->second, "specularFactor", 1.0, path + ".extensions.KHR_materials_specular"), 0.0f, 1.0f);
        const std::string pbr_path = path + ".pbrMetallicRoughness";
        mat.base_color_texture = texture_ref(pbr.baseColorTexture, true, pbr_path + ".baseColorTexture");
        mat.metallic_roughness_texture = texture_ref(pbr.metallicRoughnessTexture, false, pbr_path + ".metallicRoughnessTexture");
        mat.emissive_texture = texture_ref(g.emissiveTexture, true, path + ".emissiveTexture");
        mat.normal_texture = texture_ref(g.normalTexture, false, path + ".normalTexture");  // data, not colour
        mat.normal_scale = float(g.normalTexture.scale);
        // Types were checked on the JSON (gltf_material_json.h); values here.
        if (g.alphaMode == "MASK") mat.alpha_mode = AlphaMode::Mask;
        else if (g.alphaMode == "BLEND") mat.alpha_mode = AlphaMode::Blend;
        else if (g.alphaMode != "OPAQUE") fail(path + ".alphaMode", "must be OPAQUE, MASK or BLEND (is '" + g.alphaMode + "')");
        if (!(g.alphaCutoff >= 0.0) || !std::isfinite(float(g.alphaCutoff))) fail(path + ".alphaCutoff", "must be a finite number >= 0");
        mat.alpha_cutoff = float(g.alphaCutoff);
        mat.double_sided = g.doubleSided;
        return mat;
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
        if (t.source < 0) return -1;
        const auto key = std::make_pair(index, srgb);
        if (auto it = textures_.find(key); it != textures_.end()) return it->second;
        const tinygltf::Image& im = m_.images[std::size_t(t.source)];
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

    /// glTF's wrap enum; anything else is REPEAT, the default.
    static Wrap wrap(int mode)
    {
        return mode == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE     ? Wrap::ClampToEdge
               : mode == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT ? Wrap::MirroredRepeat
                                                              : Wrap::Repeat;
    }

    // --- cameras and lights ----------------------------------------------

    void camera(std::size_t node, const tinygltf::Node& n, const glm::dmat4& world)
    {
        const tinygltf::Camera& c = m_.cameras[std::size_t(n.camera)];
        const std::string path = at("cameras", std::size_t(n.camera));
        if (c.type != "perspective") {
            warn(path, "camera type '" + c.type + "' skipped (only perspective cameras)");
            return;
        }
        if (!(c.perspective.yfov > 0 && c.perspective.yfov < 3.14) || !(c.perspective.znear >= 0))
            fail(path + ".perspective", "yfov must be in (0, pi) and znear non-negative");
        Camera cam;
        cam.name = !c.name.empty() ? c.name : !n.name.empty() ? n.name : at("nodes", node);
        glm::dmat4 m = world;
        for (int k = 0; k < 3; ++k) {
            const double len = glm::length(glm::dvec3(m[k]));
            if (!(len > 0) || !std::isfinite(len)) fail(at("nodes", node), "camera transform is degenerate");
            m[k] /= len;
        }
        cam.camera_to_world = glm::mat4(m);
        cam.yfov = float(c.perspective.yfov);
        cam.znear = float(c.perspective.znear);
        s_.cameras.push_back(cam);
    }

    void check_light(std::size_t i) const
    {
        const tinygltf::Light& l = m_.lights[i];
        const std::string path = "extensions.KHR_lights_punctual." + at("lights", i);
        if (!l.color.empty() && l.color.size() != 3) fail(path + ".color", "must have 3 numbers");
        for (double c : l.color)
            if (!std::isfinite(float(c)) || c < 0) fail(path + ".color", "must be finite and non-negative");
        if (!std::isfinite(float(l.intensity)) || l.intensity < 0) fail(path + ".intensity", "must be finite and non-negative");
        if (!std::isfinite(float(l.range)) || l.range < 0) fail(path + ".range", "must be finite and positive");
        if (l.type == "spot") {
            const double in = l.spot.innerConeAngle, out = l.spot.outerConeAngle;
            if (!(in >= 0 && in < out && out <= 1.5707963267948966 + 1e-9))
                fail(path + ".spot", "need 0 <= innerConeAngle < outerConeAngle <= pi/2");
        }
    }

    void light(std::size_t node, const tinygltf::Value& ext, const glm::dmat4& world)
    {
        const std::string path = at("nodes", node) + ".extensions.KHR_lights_punctual";
        if (!ext.IsObject() || !ext.Has("light") || !ext.Get("light").IsInt()) fail(path, "needs an integer 'light'");
        const int index = ext.Get("light").GetNumberAsInt();
        if (index < 0 || std::size_t(index) >= m_.lights.size())
            fail(path + ".light", "index " + std::to_string(index) + " out of range (" + std::to_string(m_.lights.size()) + " defined)");
        const tinygltf::Light& l = m_.lights[std::size_t(index)];
        if (l.type != "point" && l.type != "spot") {
            warn(path, "light type '" + l.type + "' skipped (only point and spot lights have a range)");
            return;
        }
        PunctualLight out;
        out.name = l.name;
        out.path = at("nodes", node);
        out.type = l.type == "spot" ? LightType::Spot : LightType::Point;
        glm::vec3 color(1.0f);
        if (l.color.size() == 3) color = glm::vec3(float(l.color[0]), float(l.color[1]), float(l.color[2]));
        out.intensity = color * float(l.intensity);
        out.range = float(l.range);
        out.position = glm::vec3(world[3]);
        const glm::dvec3 dir = -glm::dvec3(world[2]);
        const double len = glm::length(dir);
        if (!finite(out.position) || !finite(out.intensity) || !(len > 0) || !std::isfinite(len))
            fail(at("nodes", node), "light position, direction or intensity is not finite");
        out.direction = glm::vec3(dir / len);
        if (out.type == LightType::Spot) {
            out.cos_inner = float(std::cos(l.spot.innerConeAngle));
            out.cos_outer = float(std::cos(l.spot.outerConeAngle));
        }
        s_.lights.push_back(out);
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
    Scene& s_;
    std::uint32_t default_material_ = 0;
    std::uint64_t triangles_ = 0;  ///< flattened so far (instances counted again)
    std::map<std::pair<int, bool>, int> textures_;
};

}  // namespace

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

Scene load_scene(const std::filesystem::path& file)
{
    Scene scene;
    scene.source = file.string();
    const tinygltf::Model model = load_gltf_model(file, &scene.warnings);
    Converter(model, scene).run();
    return scene;
}

}  // namespace hbig

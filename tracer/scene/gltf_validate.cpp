#include "scene/gltf_validate.h"

#include "scene/gltf_model.h"
#include "scene/gltf_nodes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

namespace hbig {
namespace {

using Size = std::uint64_t;

/// An accessor without a bufferView is all zeros (plus its sparse values):
/// nothing in the file bounds its size, so this does (1 GiB of floats).
constexpr Size kMaxViewlessComponents = Size(1) << 28;

bool valid_component_type(int t)
{
    return t == TINYGLTF_COMPONENT_TYPE_BYTE || t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || t == TINYGLTF_COMPONENT_TYPE_SHORT ||
           t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT || t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT || t == TINYGLTF_COMPONENT_TYPE_FLOAT;
}

std::string at(const char* array, std::size_t i) { return std::string(array) + "[" + std::to_string(i) + "]"; }

class Validator {
public:
    Validator(const tinygltf::Model& m, const GltfNodes& t, const std::string& name) : m_(m), t_(t), name_(name) {}

    void run()
    {
        for (std::size_t i = 0; i < m_.bufferViews.size(); ++i) buffer_view(i);
        for (std::size_t i = 0; i < m_.accessors.size(); ++i) accessor(i);
        for (std::size_t i = 0; i < m_.images.size(); ++i) image(i);
        for (std::size_t i = 0; i < m_.textures.size(); ++i) texture(i);
        for (std::size_t i = 0; i < m_.materials.size(); ++i) material(i);
        for (std::size_t i = 0; i < m_.meshes.size(); ++i) mesh(i);
        for (std::size_t i = 0; i < m_.skins.size(); ++i) skin(i);
        for (std::size_t i = 0; i < t_.nodes.size(); ++i) node(i);
        for (std::size_t i = 0; i < t_.scenes.size(); ++i)
            for (int n : t_.scenes[i])
                if (n < 0 || std::size_t(n) >= t_.nodes.size()) index(n, t_.nodes.size(), at("scenes", i) + ".nodes");
        if (m_.defaultScene >= int(t_.scenes.size()) || m_.defaultScene < -1) fail("scene", "index out of range");
        node_graph();
    }

private:
    [[noreturn]] void fail(const std::string& path, const std::string& what) const
    {
        throw SceneError(name_ + ": " + path + ": " + what);
    }

    /// An index field: -1 (absent) where allowed, else 0 <= i < size.
    void index(int i, std::size_t size, const std::string& path, bool optional = false) const
    {
        if (optional && i == -1) return;
        if (i < 0 || std::size_t(i) >= size)
            fail(path, "index " + std::to_string(i) + " out of range (" + std::to_string(size) + " defined)");
    }

    void buffer_view(std::size_t i) const
    {
        const tinygltf::BufferView& v = m_.bufferViews[i];
        const std::string path = at("bufferViews", i);
        index(v.buffer, m_.buffers.size(), path + ".buffer");
        const Size size = m_.buffers[std::size_t(v.buffer)].data.size();
        if (v.byteOffset > size || v.byteLength > size - v.byteOffset)
            fail(path, "byteOffset " + std::to_string(v.byteOffset) + " + byteLength " + std::to_string(v.byteLength) +
                           " exceeds buffers[" + std::to_string(v.buffer) + "] (" + std::to_string(size) + " bytes)");
        if (v.byteStride != 0 && (v.byteStride < 4 || v.byteStride > 252 || v.byteStride % 4 != 0))
            fail(path + ".byteStride", "must be 4..252 and a multiple of 4");
    }

    void accessor(std::size_t i) const
    {
        const tinygltf::Accessor& a = m_.accessors[i];
        const std::string path = at("accessors", i);
        if (!valid_component_type(a.componentType)) fail(path + ".componentType", "invalid");
        if (tinygltf::GetNumComponentsInType(std::uint32_t(a.type)) <= 0) fail(path + ".type", "invalid");
        const Size element = accessor_element_size(a);
        if (a.bufferView == -1) {
            // All zeros but for sparse values (glTF 3.6.2.3).
            Size components = 0;
            if (__builtin_mul_overflow(Size(a.count), Size(tinygltf::GetNumComponentsInType(std::uint32_t(a.type))), &components) ||
                components > kMaxViewlessComponents)
                fail(path, std::to_string(a.count) + " elements without a bufferView is more than " +
                               std::to_string(kMaxViewlessComponents) + " components");
        } else {
            index(a.bufferView, m_.bufferViews.size(), path + ".bufferView");
            const tinygltf::BufferView& v = m_.bufferViews[std::size_t(a.bufferView)];
            const Size stride = v.byteStride ? v.byteStride : element;
            if (stride < element) fail(path, "byteStride " + std::to_string(stride) + " is smaller than an element");
            // end = byteOffset + stride * (count - 1) + element, checked for overflow.
            Size span = 0, end = 0;
            if (a.count > 0 &&
                (__builtin_mul_overflow(Size(stride), Size(a.count - 1), &span) || __builtin_add_overflow(span, element, &end) ||
                 __builtin_add_overflow(end, Size(a.byteOffset), &end) || end > v.byteLength))
                fail(path, "byteOffset " + std::to_string(a.byteOffset) + " + " + std::to_string(a.count) + " elements of stride " +
                               std::to_string(stride) + " exceeds bufferViews[" + std::to_string(a.bufferView) + "] (" +
                               std::to_string(v.byteLength) + " bytes)");
        }
        if (a.sparse.isSparse) sparse(a, path + ".sparse");
    }

    /// A tightly packed block of count elements of size bytes at offset in a
    /// view without byteStride (sparse indices and values).
    void sparse_block(int view, int offset, Size count, Size size, const std::string& path) const
    {
        index(view, m_.bufferViews.size(), path + ".bufferView");
        const tinygltf::BufferView& v = m_.bufferViews[std::size_t(view)];
        if (v.byteStride != 0) fail(at("bufferViews", std::size_t(view)), "has a byteStride but holds sparse " + path.substr(path.rfind('.') + 1));
        if (offset < 0) fail(path + ".byteOffset", "must not be negative");
        Size end = 0;
        if (__builtin_mul_overflow(count, size, &end) || __builtin_add_overflow(end, Size(offset), &end) || end > v.byteLength)
            fail(path, "byteOffset " + std::to_string(offset) + " + " + std::to_string(count) + " elements of " + std::to_string(size) +
                           " bytes exceeds bufferViews[" + std::to_string(view) + "] (" + std::to_string(v.byteLength) + " bytes)");
    }

    /// glTF 3.6.2.3: count in [1, accessor count]; indices UNSIGNED_BYTE,
    /// UNSIGNED_SHORT or UNSIGNED_INT, strictly increasing, below the count.
    void sparse(const tinygltf::Accessor& a, const std::string& path) const
    {
        const auto& s = a.sparse;
        if (s.count < 1 || Size(s.count) > a.count)
            fail(path + ".count", std::to_string(s.count) + " must be in [1, " + std::to_string(a.count) + "] (the accessor's count)");
        const int type = s.indices.componentType;
        if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            fail(path + ".indices.componentType", "must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
        const Size isize = Size(tinygltf::GetComponentSizeInBytes(std::uint32_t(type)));
        sparse_block(s.indices.bufferView, s.indices.byteOffset, Size(s.count), isize, path + ".indices");
        sparse_block(s.values.bufferView, s.values.byteOffset, Size(s.count), accessor_element_size(a), path + ".values");
        const tinygltf::BufferView& v = m_.bufferViews[std::size_t(s.indices.bufferView)];
        const unsigned char* p = m_.buffers[std::size_t(v.buffer)].data.data() + v.byteOffset + std::size_t(s.indices.byteOffset);
        Size previous = 0;
        for (std::size_t j = 0; j < std::size_t(s.count); ++j) {
            std::uint32_t k = 0;
            std::memcpy(&k, p + j * isize, std::size_t(isize));  // little-endian
            if (k >= a.count)
                fail(path + ".indices", "index " + std::to_string(k) + " at element " + std::to_string(j) + " is out of range (" +
                                            std::to_string(a.count) + " elements)");
            if (j > 0 && k <= previous)
                fail(path + ".indices", "index " + std::to_string(k) + " at element " + std::to_string(j) +
                                            " does not increase (indices must be strictly increasing)");
            previous = k;
        }
    }

    void image(std::size_t i) const
    {
        const tinygltf::Image& im = m_.images[i];
        const std::string path = at("images", i);
        if (gltf_image_undecoded(im)) return;  // a texture showing it falls back (Converter::texture)
        if (im.width <= 0 || im.height <= 0) fail(path, "zero-size image");
        if (im.component < 1 || im.component > 4 || (im.bits != 8 && im.bits != 16))
            fail(path, "unsupported pixel format (" + std::to_string(im.component) + " channels of " + std::to_string(im.bits) + " bits)");
        Size bytes = 0;
        if (__builtin_mul_overflow(Size(im.width), Size(im.height), &bytes) ||
            __builtin_mul_overflow(bytes, Size(im.component) * Size(im.bits / 8), &bytes) || bytes != im.image.size())
            fail(path, "decoded pixel data does not match its size");
    }

    void texture(std::size_t i) const
    {
        const tinygltf::Texture& t = m_.textures[i];
        index(t.source, m_.images.size(), at("textures", i) + ".source", true);
        index(t.sampler, m_.samplers.size(), at("textures", i) + ".sampler", true);
        for (const auto& [ext, value] : t.extensions)  // EXT_texture_webp and the other images' sources
            if (value.IsObject() && value.Has("source"))
                index(value.Get("source").GetNumberAsInt(), m_.images.size(), at("textures", i) + ".extensions." + ext + ".source", true);
    }

    void material(std::size_t i) const
    {
        const tinygltf::Material& mat = m_.materials[i];
        const std::string path = at("materials", i);
        const auto& pbr = mat.pbrMetallicRoughness;
        index(pbr.baseColorTexture.index, m_.textures.size(), path + ".pbrMetallicRoughness.baseColorTexture.index", true);
        index(pbr.metallicRoughnessTexture.index, m_.textures.size(),
              path + ".pbrMetallicRoughness.metallicRoughnessTexture.index", true);
        index(mat.emissiveTexture.index, m_.textures.size(), path + ".emissiveTexture.index", true);
        index(mat.normalTexture.index, m_.textures.size(), path + ".normalTexture.index", true);
        if (!std::isfinite(float(mat.normalTexture.scale))) fail(path + ".normalTexture.scale", "not finite");
        for (double v : pbr.baseColorFactor)
            if (!std::isfinite(v)) fail(path + ".pbrMetallicRoughness.baseColorFactor", "not finite");
        for (double v : mat.emissiveFactor)
            if (!std::isfinite(v)) fail(path + ".emissiveFactor", "not finite");
        if (!std::isfinite(pbr.metallicFactor) || !std::isfinite(pbr.roughnessFactor))
            fail(path + ".pbrMetallicRoughness", "metallicFactor or roughnessFactor not finite");
    }

    void mesh(std::size_t i) const
    {
        const tinygltf::Mesh& mesh = m_.meshes[i];
        for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
            const tinygltf::Primitive& prim = mesh.primitives[p];
            const std::string path = at("meshes", i) + "." + at("primitives", p);
            for (const auto& [attr, acc] : prim.attributes) index(acc, m_.accessors.size(), path + ".attributes." + attr);
            index(prim.indices, m_.accessors.size(), path + ".indices", true);
            index(prim.material, m_.materials.size(), path + ".material", true);
            for (std::size_t t = 0; t < prim.targets.size(); ++t)
                for (const auto& [attr, acc] : prim.targets[t]) index(acc, m_.accessors.size(), path + "." + at("targets", t) + "." + attr);
            if (prim.targets.size() != mesh.primitives[0].targets.size())
                fail(path + ".targets", "has " + std::to_string(prim.targets.size()) + " morph targets, primitives[0] " +
                                            std::to_string(mesh.primitives[0].targets.size()) + " (all primitives must have as many)");
        }
        weights(mesh.weights, mesh.primitives.empty() ? 0 : mesh.primitives[0].targets.size(), at("meshes", i) + ".weights");
    }

    /// Morph weights: one finite number per target, or none.
    void weights(const std::vector<double>& w, std::size_t targets, const std::string& path) const
    {
        if (!w.empty() && w.size() != targets)
            fail(path, std::to_string(w.size()) + " weights for " + std::to_string(targets) + " morph targets");
        for (double x : w)
            if (!std::isfinite(x)) fail(path, "not finite");
    }

    void skin(std::size_t i) const
    {
        const tinygltf::Skin& s = m_.skins[i];
        const std::string path = at("skins", i);
        if (s.joints.empty()) fail(path + ".joints", "must name at least one node");
        for (std::size_t j = 0; j < s.joints.size(); ++j) index(s.joints[j], t_.nodes.size(), path + "." + at("joints", j));
        index(s.skeleton, t_.nodes.size(), path + ".skeleton", true);
        index(s.inverseBindMatrices, m_.accessors.size(), path + ".inverseBindMatrices", true);
        if (s.inverseBindMatrices >= 0) {
            const tinygltf::Accessor& a = m_.accessors[std::size_t(s.inverseBindMatrices)];
            if (a.type != TINYGLTF_TYPE_MAT4 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
                fail(path + ".inverseBindMatrices", "must be MAT4 of FLOAT");
            if (a.count < s.joints.size())
                fail(path + ".inverseBindMatrices", std::to_string(a.count) + " matrices for " + std::to_string(s.joints.size()) + " joints");
        }
    }

    /// A node's references. Its numbers are finite (the parser refuses
    /// others) and its arrays of the schema's lengths.
    void node(std::size_t i) const
    {
        const GltfNode& n = t_.nodes[i];
        // The path is spelled only for a message: a scene may have a million nodes.
        const auto path = [&](const char* field) { return at("nodes", i) + "." + field; };
        const auto ref = [&](int k, std::size_t size, const char* field) {
            if (k != -1 && (k < 0 || std::size_t(k) >= size)) index(k, size, path(field));
        };
        ref(n.mesh, m_.meshes.size(), "mesh");
        ref(n.camera, m_.cameras.size(), "camera");
        ref(n.skin, m_.skins.size(), "skin");
        if (n.mesh >= 0 && !m_.meshes[std::size_t(n.mesh)].primitives.empty() && !n.weights.empty())
            weights(n.weights, m_.meshes[std::size_t(n.mesh)].primitives[0].targets.size(), path("weights"));
        for (int c : n.children)
            if (c < 0 || std::size_t(c) >= t_.nodes.size()) index(c, t_.nodes.size(), path("children"));
    }

    /// glTF node graphs are disjoint strict trees: one parent at most, no cycles.
    void node_graph() const
    {
        std::vector<int> parent(t_.nodes.size(), -1);
        for (std::size_t i = 0; i < t_.nodes.size(); ++i)
            for (int c : t_.nodes[i].children) {
                if (std::size_t(c) == i) fail(at("nodes", i), "node graph is recursive (the node is its own child)");
                if (parent[std::size_t(c)] != -1)
                    fail(at("nodes", std::size_t(c)), "has two parents (nodes[" + std::to_string(parent[std::size_t(c)]) +
                                                          "] and nodes[" + std::to_string(i) + "]); node graphs must be trees");
                parent[std::size_t(c)] = int(i);
            }
        // With one parent each, a cycle is a parent chain that comes back.
        std::vector<unsigned char> state(t_.nodes.size(), 0);  // 0 new, 1 on this walk, 2 done
        for (std::size_t i = 0; i < t_.nodes.size(); ++i) {
            std::vector<std::size_t> walk;
            std::size_t n = i;
            while (state[n] != 2) {
                if (state[n] == 1) fail(at("nodes", n), "node graph is recursive (the node is its own ancestor)");
                state[n] = 1;
                walk.push_back(n);
                if (parent[n] == -1) break;
                n = std::size_t(parent[n]);
            }
            for (std::size_t w : walk) state[w] = 2;
        }
    }

    const tinygltf::Model& m_;
    const GltfNodes& t_;
    const std::string& name_;
};

}  // namespace

std::size_t accessor_element_size(const tinygltf::Accessor& a)
{
    const std::size_t size = std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(a.componentType)));
    const std::size_t n = std::size_t(tinygltf::GetNumComponentsInType(std::uint32_t(a.type)));
    // Matrix columns start on 4-byte boundaries (MAT2 and MAT3 of bytes, MAT3 of shorts).
    const std::size_t columns = a.type == TINYGLTF_TYPE_MAT2 ? 2 : a.type == TINYGLTF_TYPE_MAT3 ? 3 : a.type == TINYGLTF_TYPE_MAT4 ? 4 : 1;
    return columns == 1 ? size * n : columns * ((n / columns * size + 3) & ~std::size_t(3));
}

std::size_t accessor_stride(const tinygltf::Model& model, const tinygltf::Accessor& a)
{
    const tinygltf::BufferView& v = model.bufferViews[std::size_t(a.bufferView)];
    return v.byteStride ? v.byteStride : accessor_element_size(a);
}

const unsigned char* accessor_data(const tinygltf::Model& model, const tinygltf::Accessor& a)
{
    const tinygltf::BufferView& v = model.bufferViews[std::size_t(a.bufferView)];
    return model.buffers[std::size_t(v.buffer)].data.data() + v.byteOffset + a.byteOffset;
}

void validate_gltf_model(const tinygltf::Model& model, const GltfNodes& nodes, const std::string& name)
{
    Validator(model, nodes, name).run();
}

}  // namespace hbig

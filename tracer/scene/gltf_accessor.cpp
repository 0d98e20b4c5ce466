#include "scene/gltf_accessor.h"

#include "scene/gltf_model.h"

#include <algorithm>
#include <cstring>

namespace hbig {
namespace {

template <class T>
T load(const unsigned char* p)
{
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
}

float decode_float(const unsigned char* p, int type, bool normalized)
{
    switch (type) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return load<float>(p);
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            const float c = float(load<std::int8_t>(p));
            return normalized ? std::max(c / 127.0f, -1.0f) : c;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
            const float c = float(load<std::uint8_t>(p));
            return normalized ? c / 255.0f : c;
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            const float c = float(load<std::int16_t>(p));
            return normalized ? std::max(c / 32767.0f, -1.0f) : c;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            const float c = float(load<std::uint16_t>(p));
            return normalized ? c / 65535.0f : c;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return float(load<std::uint32_t>(p));
        default: return 0.0f;  // refused by the validation
    }
}

std::uint32_t decode_uint(const unsigned char* p, int type, bool)
{
    switch (type) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return load<std::uint8_t>(p);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return load<std::uint16_t>(p);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return load<std::uint32_t>(p);
        default: return 0;
    }
}

/// Element layout: matrix columns of byte or short components start on
/// 4-byte boundaries (glTF's data alignment rule).
struct Layout {
    int columns, rows;
    std::size_t component, column_stride;
};

Layout layout(const tinygltf::Accessor& a)
{
    const int n = accessor_components(a);
    const std::size_t size = std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(a.componentType)));
    const int columns = a.type == TINYGLTF_TYPE_MAT2 ? 2 : a.type == TINYGLTF_TYPE_MAT3 ? 3 : a.type == TINYGLTF_TYPE_MAT4 ? 4 : 1;
    const int rows = n / columns;
    return {columns, rows, size, (std::size_t(rows) * size + 3) & ~std::size_t(3)};
}

template <class T, class Decode>
void read_element(const unsigned char* p, const tinygltf::Accessor& a, const Layout& l, Decode decode, T* out)
{
    for (int c = 0; c < l.columns; ++c)
        for (int r = 0; r < l.rows; ++r)
            out[c * l.rows + r] = decode(p + std::size_t(c) * l.column_stride + std::size_t(r) * l.component, a.componentType, a.normalized);
}

template <class T, class Decode>
std::vector<T> read_elements(const tinygltf::Model& m, const tinygltf::Accessor& a, Decode decode)
{
    const std::size_t n = std::size_t(accessor_components(a));
    const Layout l = layout(a);
    std::vector<T> out(a.count * n, T(0));  // sizes validated (gltf_validate.cpp)
    if (a.bufferView >= 0) {
        const unsigned char* p = accessor_data(m, a);
        const std::size_t stride = accessor_stride(m, a);
        for (std::size_t k = 0; k < a.count; ++k) read_element(p + k * stride, a, l, decode, &out[k * n]);
    }
    if (a.sparse.isSparse) {
        const auto& s = a.sparse;
        const tinygltf::BufferView& iv = m.bufferViews[std::size_t(s.indices.bufferView)];
        const tinygltf::BufferView& vv = m.bufferViews[std::size_t(s.values.bufferView)];
        const unsigned char* ip = m.buffers[std::size_t(iv.buffer)].data.data() + iv.byteOffset + std::size_t(s.indices.byteOffset);
        const unsigned char* vp = m.buffers[std::size_t(vv.buffer)].data.data() + vv.byteOffset + std::size_t(s.values.byteOffset);
        const std::size_t isize = std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(s.indices.componentType)));
        const std::size_t esize = accessor_element_size(a);
        for (std::size_t j = 0; j < std::size_t(s.count); ++j) {
            const std::size_t k = decode_uint(ip + j * isize, s.indices.componentType, false);  // validated < count
            read_element(vp + j * esize, a, l, decode, &out[k * n]);
        }
    }
    return out;
}

}  // namespace

int accessor_components(const tinygltf::Accessor& a) { return tinygltf::GetNumComponentsInType(std::uint32_t(a.type)); }

std::vector<float> read_accessor_floats(const tinygltf::Model& model, const tinygltf::Accessor& accessor)
{
    return read_elements<float>(model, accessor, decode_float);
}

std::vector<std::uint32_t> read_accessor_uints(const tinygltf::Model& model, const tinygltf::Accessor& accessor)
{
    return read_elements<std::uint32_t>(model, accessor, decode_uint);
}

}  // namespace hbig

// shaders.h - the builder's compute shaders, compiled to SPIR-V at build
// time (hbig_gpu/CMakeLists.txt) and embedded here.
#pragma once

#include <cstdint>
#include <span>

namespace hbig::gpu {

enum class Shader {
    CentroidBounds,
    MortonScale,
    Morton,
    SortCount,
    SortScan,
    SortScatter,
    Ranges,
    BitmaskSweep,
    BitmaskPaper,
    Hierarchy,
};
inline constexpr int kShaderCount = 10;

/// The SPIR-V words of a shader.
std::span<const std::uint32_t> spirv(Shader s);
/// Its file name, for messages.
const char* shader_name(Shader s);

}  // namespace hbig::gpu

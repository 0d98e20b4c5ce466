// shaders.cpp - the embedded SPIR-V (headers written by glslangValidator --vn).
#include "shaders.h"

#include <stdint.h>

namespace hbig::gpu {
namespace {
#include "bitmask_paper.spv.h"
#include "bitmask_sweep.spv.h"
#include "centroid_bounds.spv.h"
#include "hierarchy.spv.h"
#include "morton.spv.h"
#include "morton_scale.spv.h"
#include "ranges.spv.h"
#include "sort_count.spv.h"
#include "sort_scan.spv.h"
#include "sort_scatter.spv.h"
}  // namespace

std::span<const std::uint32_t> spirv(Shader s)
{
    switch (s) {
    case Shader::CentroidBounds: return kSpvCentroidBounds;
    case Shader::MortonScale: return kSpvMortonScale;
    case Shader::Morton: return kSpvMorton;
    case Shader::SortCount: return kSpvSortCount;
    case Shader::SortScan: return kSpvSortScan;
    case Shader::SortScatter: return kSpvSortScatter;
    case Shader::Ranges: return kSpvRanges;
    case Shader::BitmaskSweep: return kSpvBitmaskSweep;
    case Shader::BitmaskPaper: return kSpvBitmaskPaper;
    case Shader::Hierarchy: return kSpvHierarchy;
    }
    return {};
}

const char* shader_name(Shader s)
{
    switch (s) {
    case Shader::CentroidBounds: return "centroid_bounds.comp";
    case Shader::MortonScale: return "morton_scale.comp";
    case Shader::Morton: return "morton.comp";
    case Shader::SortCount: return "sort_count.comp";
    case Shader::SortScan: return "sort_scan.comp";
    case Shader::SortScatter: return "sort_scatter.comp";
    case Shader::Ranges: return "ranges.comp";
    case Shader::BitmaskSweep: return "bitmask_sweep.comp";
    case Shader::BitmaskPaper: return "bitmask_paper.comp";
    case Shader::Hierarchy: return "hierarchy.comp";
    }
    return "?";
}

}  // namespace hbig::gpu

#include "scene/decal.h"

#include <cmath>
#include <limits>

namespace hbig {
namespace {

/// Below this |det| relative to the product of the axis lengths, the box is
/// treated as flat (its inverse would be meaningless).
constexpr double kSingular = 1e-9;

bool finite(const glm::dmat4& m)
{
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) return false;
    return true;
}

/// x rounded to the float at or below (down) / at or above (up) it.
float round_float(double x, bool up)
{
    const float f = float(x);
    if (up && double(f) < x) return std::nextafter(f, std::numeric_limits<float>::infinity());
    if (!up && double(f) > x) return std::nextafter(f, -std::numeric_limits<float>::infinity());
    return f;
}

}  // namespace

std::optional<std::string> set_decal_transform(Decal& d, const glm::dmat4& world)
{
    if (!finite(world)) return "its world transform is not finite";
    if (world[0][3] != 0.0 || world[1][3] != 0.0 || world[2][3] != 0.0 || world[3][3] != 1.0)
        return "its world transform is not affine";
    const glm::dmat3 m(world);
    constexpr double kFloatMax = double(std::numeric_limits<float>::max());
    const glm::dvec3 length(glm::length(m[0]), glm::length(m[1]), glm::length(m[2]));
    for (int a = 0; a < 3; ++a)
        if (!(length[a] < kFloatMax)) return "its box exceeds the float range";
    // |det| relative to the axis lengths: 1 for orthogonal axes, 0 when flat.
    const double flatness = length.x > 0 && length.y > 0 && length.z > 0
                                ? std::fabs(glm::determinant(glm::dmat3(m[0] / length.x, m[1] / length.y, m[2] / length.z)))
                                : 0.0;
    if (!(flatness > kSingular)) return "its world transform is singular (a flat box)";
    const glm::dmat4 inverse = glm::inverse(world);
    if (!finite(inverse)) return "its world transform cannot be inverted";

    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (int k = 0; k < 8; ++k) {
        const glm::dvec3 c(k & 1 ? 1.0 : -1.0, k & 2 ? 1.0 : -1.0, k & 4 ? 1.0 : -1.0);
        const glm::dvec3 w = glm::dvec3(world * glm::dvec4(c, 1.0));
        lo = glm::min(lo, w);
        hi = glm::max(hi, w);
    }
    for (int a = 0; a < 3; ++a)
        if (!(std::fabs(lo[a]) < kFloatMax && std::fabs(hi[a]) < kFloatMax)) return "its box exceeds the float range";

    const glm::mat4 to_local(inverse);
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(to_local[c][r])) return "its inverse transform exceeds the float range";
    d.world_to_local = to_local;
    d.projector_axis = glm::vec3(glm::normalize(m[2]));
    d.bounds = {{round_float(lo.x, false), round_float(lo.y, false), round_float(lo.z, false)},
                {round_float(hi.x, true), round_float(hi.y, true), round_float(hi.z, true)}};
    return std::nullopt;
}

}  // namespace hbig

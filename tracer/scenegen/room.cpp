#include "scenegen/room.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace hbig {

Box room(const RoomLayout& o)
{
    Box r;
    for (int a = 0; a < 3; ++a) {
        r.lo[a] = o.offset + kRoom.lo[a] * o.scale;
        r.hi[a] = o.offset + kRoom.hi[a] * o.scale;
    }
    return r;
}

std::vector<Box> room_boxes(std::uint32_t n, std::uint64_t seed, const RoomLayout& o)
{
    const Box r = room(o);
    const double volume = double(kRoom.hi.x - kRoom.lo.x) * (kRoom.hi.y - kRoom.lo.y) * (kRoom.hi.z - kRoom.lo.z);
    const double side = double(o.scale) * std::cbrt(o.per_point * volume / std::max(1u, n));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> ux(r.lo.x, r.hi.x), uy(r.lo.y, r.hi.y), uz(r.lo.z, r.hi.z);
    std::uniform_real_distribution<float> size(1.0f - o.jitter, 1.0f + o.jitter);
    std::vector<Box> boxes(n);
    for (Box& b : boxes) {
        const Vec3 c{ux(rng), uy(rng), uz(rng)};
        const float h = float(side * 0.5) * size(rng);
        b = {{c.x - h, c.y - h, c.z - h}, {c.x + h, c.y + h, c.z + h}};
    }
    return boxes;
}

std::vector<Vec3> room_points(std::size_t m, std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> ux(kRoom.lo.x, kRoom.hi.x), uy(kRoom.lo.y, kRoom.hi.y),
        uz(kRoom.lo.z, kRoom.hi.z);
    std::vector<Vec3> p(m);
    for (Vec3& v : p) v = {ux(rng), uy(rng), uz(rng)};
    return p;
}

}  // namespace hbig

// embree-anyhit:K - the paper's ray-tracing "TLAS" decal method on Embree:
// the boxes in their own Embree scene (user geometry), queried with a very
// short ray from the point; the intersection callback keeps a box whose
// closed box contains the ray's origin, at most K of them, and ignores the
// rest (it never commits a hit, so traversal goes on and the ignored ones
// are counted). Deliberately lossy beyond K: which K survive depends on the
// BVH traversal order, as with a GPU any-hit shader.
#include "embree/embree.h"
#include "lookup/lookup.h"
#include <hbig/stopwatch.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace hbig {
namespace {

/// The ray's context: Embree hands it back to the callback.
struct AnyHitContext {
    RTCIntersectContext embree;  // first, so the callback can cast back
    const Box* boxes;
    Vec3 p;
    std::uint32_t limit;
    std::uint32_t kept, dropped;
    std::vector<std::uint32_t>* out;
};

class EmbreeAnyHitLookup final : public Lookup {
public:
    EmbreeAnyHitLookup(std::uint32_t limit, std::span<const Box> entries, const LookupOptions& options)
        : name_("embree-anyhit:" + std::to_string(limit)), limit_(limit), device_(options.hbig.threads),
          boxes_(entries.begin(), entries.end())
    {
        Stopwatch clock;
        validate_entries(boxes_);
        scene_ = make_box_scene(device_, boxes_.data(), boxes_.size(), &EmbreeAnyHitLookup::bounds,
                                &EmbreeAnyHitLookup::intersect, &EmbreeAnyHitLookup::occluded);
        stats_.build_ms = clock.ms();
        stats_.memory_bytes = device_.allocated_bytes() + boxes_.size() * sizeof(Box);
    }

    const std::string& name() const override { return name_; }
    void candidates(Vec3 p, std::vector<std::uint32_t>& out) const override { candidates_counting_drops(p, out); }
    std::uint32_t candidates_counting_drops(Vec3 p, std::vector<std::uint32_t>& out) const override
    {
        if (boxes_.empty()) return 0;
        AnyHitContext c{{}, boxes_.data(), p, limit_, 0, 0, &out};
        rtcInitIntersectContext(&c.embree);
        RTCRayHit rh{};
        rh.ray.org_x = clamp_to_embree_reach(p.x);
        rh.ray.org_y = clamp_to_embree_reach(p.y);
        rh.ray.org_z = clamp_to_embree_reach(p.z);
        // A diagonal direction: no zero component, so no 0 * inf in the slab tests.
        rh.ray.dir_x = rh.ray.dir_y = rh.ray.dir_z = 0.57735026f;
        rh.ray.tnear = 0.0f;
        // Short, but long enough for Embree's box tests at this magnitude;
        // boxes further along the ray fail the containment test.
        rh.ray.tfar = 1e-5f * std::max({1.0f, std::fabs(rh.ray.org_x), std::fabs(rh.ray.org_y), std::fabs(rh.ray.org_z)});
        rh.ray.mask = 0xFFFFFFFFu;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene_.get(), &c.embree, &rh);
        return c.dropped;
    }
    bool exact() const override { return false; }
    const LookupStats& stats() const override { return stats_; }

private:
    /// Bounds padded by a few float steps, so that a point on a face, edge or
    /// corner is strictly inside and a ray leaving through that face still
    /// enters the box; the callback tests the original box.
    static void bounds(const RTCBoundsFunctionArguments* args)
    {
        const Box& b = static_cast<const Box*>(args->geometryUserPtr)[args->primID];
        float lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            const float pad = (std::max(std::fabs(b.lo[a]), std::fabs(b.hi[a])) + (b.hi[a] - b.lo[a])) * 0x1p-20f + 1e-30f;
            lo[a] = clamp_to_embree_reach(b.lo[a] - pad);
            hi[a] = clamp_to_embree_reach(b.hi[a] + pad);
        }
        args->bounds_o->lower_x = lo[0];
        args->bounds_o->lower_y = lo[1];
        args->bounds_o->lower_z = lo[2];
        args->bounds_o->upper_x = hi[0];
        args->bounds_o->upper_y = hi[1];
        args->bounds_o->upper_z = hi[2];
    }
    /// The "any-hit shader": keep the box if it contains the origin, at most K; never commit a hit.
    static void intersect(const RTCIntersectFunctionNArguments* args)
    {
        if (!args->valid[0]) return;
        auto* c = reinterpret_cast<AnyHitContext*>(args->context);
        if (!c->boxes[args->primID].contains(c->p)) return;
        if (c->kept < c->limit) {
            c->out->push_back(args->primID);
            ++c->kept;
        } else {
            ++c->dropped;
        }
    }
    static void occluded(const RTCOccludedFunctionNArguments*) {}

    std::string name_;
    std::uint32_t limit_;
    EmbreeDevice device_;
    std::vector<Box> boxes_;
    EmbreeScene scene_;
    LookupStats stats_;
};

}  // namespace

std::unique_ptr<Lookup> make_embree_anyhit_lookup(std::uint32_t limit, std::span<const Box> entries,
                                                  const LookupOptions& options)
{
    return std::make_unique<EmbreeAnyHitLookup>(limit, entries, options);
}

}  // namespace hbig

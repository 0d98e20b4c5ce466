// embree: an Embree BVH over the entry boxes (user geometry), queried with
// rtcPointQuery at radius 0; the callback keeps a box only when the closed
// box contains the point, so the result is exact.
// Bounds and points are clamped to Embree's reach (clamp_to_embree_reach).
#include "embree/embree.h"
#include "lookup/lookup.h"
#include <hbig/stopwatch.h>

namespace hbig {
namespace {

struct QueryState {
    const Box* boxes;
    Vec3 p;
    std::vector<std::uint32_t>* out;
};

class EmbreeLookup final : public Lookup {
public:
    EmbreeLookup(std::span<const Box> entries, const LookupOptions& options)
        : device_(options.hbig.threads), boxes_(entries.begin(), entries.end())
    {
        Stopwatch clock;
        validate_entries(boxes_);
        scene_ = make_box_scene(device_, boxes_.data(), boxes_.size(), &EmbreeLookup::bounds);
        stats_.build_ms = clock.ms();
        stats_.memory_bytes = device_.allocated_bytes() + boxes_.size() * sizeof(Box);
    }

    /// Over the same device and scene: the boxes copied into its array and
    /// the geometry recommitted (Embree builds the BVH anew over them).
    bool rebuild(std::span<const Box> entries, const LookupOptions&) override
    {
        Stopwatch clock;
        validate_entries(entries);
        boxes_.assign(entries.begin(), entries.end());
        update_box_scene(device_, scene_.get(), boxes_.data(), boxes_.size(), &EmbreeLookup::bounds);
        stats_.build_ms = clock.ms();
        stats_.memory_bytes = device_.allocated_bytes() + boxes_.size() * sizeof(Box);
        return true;
    }
    const std::string& name() const override { return name_; }
    void candidates(Vec3 p, std::vector<std::uint32_t>& out) const override
    {
        if (boxes_.empty()) return;
        RTCPointQuery q;
        q.x = clamp_to_embree_reach(p.x);
        q.y = clamp_to_embree_reach(p.y);
        q.z = clamp_to_embree_reach(p.z);
        q.time = 0.0f;
        q.radius = 0.0f;
        RTCPointQueryContext context;
        rtcInitPointQueryContext(&context);
        QueryState state{boxes_.data(), p, &out};
        rtcPointQuery(scene_.get(), &q, &context, &EmbreeLookup::visit, &state);
    }
    bool exact() const override { return true; }
    const LookupStats& stats() const override { return stats_; }

private:
    static void bounds(const RTCBoundsFunctionArguments* args)
    {
        const Box& b = static_cast<const Box*>(args->geometryUserPtr)[args->primID];
        args->bounds_o->lower_x = clamp_to_embree_reach(b.lo.x);
        args->bounds_o->lower_y = clamp_to_embree_reach(b.lo.y);
        args->bounds_o->lower_z = clamp_to_embree_reach(b.lo.z);
        args->bounds_o->upper_x = clamp_to_embree_reach(b.hi.x);
        args->bounds_o->upper_y = clamp_to_embree_reach(b.hi.y);
        args->bounds_o->upper_z = clamp_to_embree_reach(b.hi.z);
    }
    static bool visit(RTCPointQueryFunctionArguments* args)
    {
        auto* s = static_cast<QueryState*>(args->userPtr);
        if (s->boxes[args->primID].contains(s->p)) s->out->push_back(args->primID);
        return false;  // the query radius stays 0
    }

    std::string name_ = "embree";
    EmbreeDevice device_;
    std::vector<Box> boxes_;
    EmbreeScene scene_;
    LookupStats stats_;
};

}  // namespace

std::unique_ptr<Lookup> make_embree_lookup(std::uint32_t, std::span<const Box> entries, const LookupOptions& options)
{
    return std::make_unique<EmbreeLookup>(entries, options);
}

}  // namespace hbig

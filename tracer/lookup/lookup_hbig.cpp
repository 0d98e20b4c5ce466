// hbig: the Hierarchical Bitmask Implicit Grid, built by the CPU mirror or
// the GPU builder. Candidates are a superset of the containing boxes.
#include "lookup/lookup.h"
#include "lookup/timer.h"

namespace hbig {
namespace {

class HbigLookup final : public Lookup {
public:
    HbigLookup(std::span<const Box> entries, const LookupOptions& options)
    {
        Stopwatch clock;
        if (options.backend == Backend::Gpu && options.notice)
            options.notice("hbig: this build has no Vulkan builder; building the HBIG on the CPU");
        grid_ = Grid::build(entries, options.hbig);
        stats_.build_ms = clock.ms();
        stats_.memory_bytes = grid_.memory_bytes();
        stats_.phases = grid_.timings();
        stats_.backend = "cpu";
    }
    const std::string& name() const override { return name_; }
    void candidates(Vec3 p, std::vector<std::uint32_t>& out) const override
    {
        grid_.for_each_candidate(p, [&](std::uint32_t i) { out.push_back(i); });
    }
    bool exact() const override { return false; }
    const LookupStats& stats() const override { return stats_; }
    const Grid& grid() const { return grid_; }

private:
    std::string name_ = "hbig";
    Grid grid_;
    LookupStats stats_;
};

}  // namespace

std::unique_ptr<Lookup> make_hbig_lookup(std::span<const Box> entries, const LookupOptions& options)
{
    return std::make_unique<HbigLookup>(entries, options);
}

}  // namespace hbig

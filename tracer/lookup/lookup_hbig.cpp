// hbig: the Hierarchical Bitmask Implicit Grid, built by the CPU mirror or
// the GPU builder. Candidates are a superset of the containing boxes.
#include "lookup/lookup.h"
#include <hbig/stopwatch.h>

#include <hbig/gpu.h>

#include <memory>
#include <mutex>

namespace hbig {
namespace {

/// The process-wide GPU context and builder, created on first use (and
/// again when another device is asked for). Builds are serialised.
struct SharedGpu {
    std::mutex mutex;
    std::unique_ptr<GpuContext> context;
    std::unique_ptr<GpuBuilder> builder;
    std::string selector, unavailable;
    bool tried = false;
};

SharedGpu& shared_gpu()
{
    static SharedGpu s;
    return s;
}

/// The builder for this device selector, or null (with the reason) when the
/// machine has no Vulkan device. Other errors (a missing named device) throw.
GpuBuilder* gpu_builder(SharedGpu& s, const std::string& selector)
{
    if (s.tried && s.selector == selector) return s.builder.get();
    s.builder.reset();
    s.context.reset();
    s.tried = true;
    s.selector = selector;
    s.unavailable.clear();
    try {
        GpuContextOptions o;
        o.device = selector;
        s.context = std::make_unique<GpuContext>(o);
        s.builder = std::make_unique<GpuBuilder>(*s.context);
    } catch (const GpuUnavailable& e) {
        s.unavailable = e.what();
        s.context.reset();
    } catch (...) {
        s.tried = false;
        throw;
    }
    return s.builder.get();
}

class HbigLookup final : public Lookup {
public:
    HbigLookup(std::span<const Box> entries, const LookupOptions& options) { build(entries, options); }
    /// Into the grid's own arrays (Grid::rebuild, or the GPU builder's
    /// readback into them, through the process's Vulkan buffers): no
    /// allocation while the counts and resolution stay.
    bool rebuild(std::span<const Box> entries, const LookupOptions& options) override
    {
        build(entries, options);
        return true;
    }
    const std::string& name() const override { return name_; }
    void candidates(Vec3 p, std::vector<std::uint32_t>& out) const override
    {
        grid_.for_each_candidate(p, [&](std::uint32_t i) { out.push_back(i); });
    }
    void candidates(std::span<const Vec3> points, std::vector<std::uint32_t>& out, std::vector<std::size_t>& ends) const override
    {
        std::size_t next = 0;  // the next point whose end is still to be written
        grid_.for_each_candidate(points, [&](std::size_t k, std::uint32_t i) {
            for (; next < k; ++next) ends.push_back(out.size());
            out.push_back(i);
        });
        for (; next < points.size(); ++next) ends.push_back(out.size());
    }
    bool exact() const override { return false; }
    std::uint64_t cell_key(Vec3 p) const override
    {
        if (grid_.entries() == 0 || !grid_.bounds().contains(p)) return kOutsideCell;
        return std::uint64_t(grid_.slab(0, p.x)) | std::uint64_t(grid_.slab(1, p.y)) << 16 |
               std::uint64_t(grid_.slab(2, p.z)) << 32;  // slabs < 65536
    }
    const LookupStats& stats() const override { return stats_; }

private:
    void build(std::span<const Box> entries, const LookupOptions& options)
    {
        Stopwatch clock;
        stats_ = {};
        if (options.backend == Backend::Gpu && build_on_gpu(entries, options)) return;
        grid_.rebuild(entries, options.hbig);
        stats_.build_ms = clock.ms();
        stats_.memory_bytes = grid_.memory_bytes();
        stats_.phases = grid_.timings();
        stats_.backend = "cpu";
    }

    /// Builds on the GPU; false (after one notice) when no Vulkan device exists.
    bool build_on_gpu(std::span<const Box> entries, const LookupOptions& options)
    {
        SharedGpu& s = shared_gpu();
        const std::lock_guard<std::mutex> lock(s.mutex);
        GpuBuilder* builder = gpu_builder(s, options.vk_device);
        if (!builder) {
            if (options.notice)
                options.notice("hbig: no Vulkan device (" + s.unavailable + "); building the HBIG on the CPU");
            return false;
        }
        builder->build(entries, options.hbig, grid_);
        const GpuTimings& t = builder->timings();
        stats_.build_ms = t.total_ms;  // the context and pipelines, made once, apart
        stats_.memory_bytes = grid_.memory_bytes();
        stats_.backend = "gpu";
        stats_.phases.sort_ms = t.sort_ms;
        stats_.phases.ranges_ms = t.ranges_ms;
        stats_.phases.bitmask_ms = t.bitmask_ms;
        stats_.phases.hierarchy_ms = t.hierarchy_ms;
        stats_.phases.total_ms = t.total_ms;
        stats_.upload_ms = t.upload_ms;
        stats_.readback_ms = t.readback_ms;
        stats_.pipeline_ms = builder->pipeline_ms();
        stats_.device = builder->context().device().name;
        stats_.axis_parts = t.axis_parts;
        return true;
    }

    std::string name_ = "hbig";
    Grid grid_;
    LookupStats stats_;
};

}  // namespace

std::unique_ptr<Lookup> make_hbig_lookup(std::uint32_t, std::span<const Box> entries, const LookupOptions& options)
{
    return std::make_unique<HbigLookup>(entries, options);
}

}  // namespace hbig

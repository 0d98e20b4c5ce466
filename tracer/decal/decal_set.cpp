#include "decal/decal_set.h"

#include <hbig/stopwatch.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <utility>
#include <vector>

namespace hbig {

namespace {

/// (order, node) as one unsigned key with the same ordering: the sign bit
/// flipped makes int order compare as unsigned.
std::uint64_t blend_key(const Decal& d)
{
    return std::uint64_t(std::uint32_t(d.order) ^ 0x80000000u) << 32 | d.node;
}

constexpr std::size_t kGrain = 4096;

/// Stable LSD radix sort by key, 11 bits a digit: equal keys keep their
/// input order (ascending decal). A digit that every key shares moves
/// nothing and is skipped (the high bits of order and node mostly are).
void radix_sort(PodBuffer<BlendRank>& ranks)
{
    constexpr unsigned kBits = 11, kDigits = (64 + kBits - 1) / kBits;
    constexpr std::uint32_t kBuckets = 1u << kBits;
    const std::size_t n = ranks.size();
    std::vector<std::array<std::uint32_t, kBuckets>> count(kDigits);
    for (std::size_t i = 0; i < n; ++i)
        for (unsigned d = 0; d < kDigits; ++d) ++count[d][(ranks[i].key >> (d * kBits)) & (kBuckets - 1)];
    PodBuffer<BlendRank> out;
    for (unsigned d = 0; d < kDigits; ++d) {
        std::array<std::uint32_t, kBuckets>& c = count[d];
        if (n == 0 || c[(ranks[0].key >> (d * kBits)) & (kBuckets - 1)] == n) continue;
        std::uint32_t sum = 0;
        for (std::uint32_t& b : c) sum += std::exchange(b, sum);
        out.resize(n);
        for (std::size_t i = 0; i < n; ++i) out[c[(ranks[i].key >> (d * kBits)) & (kBuckets - 1)]++] = ranks[i];
        ranks.swap(out);
    }
}

}  // namespace

DecalSet::DecalSet(const Scene& scene, const Strategy& strategy, const LookupOptions& options) { rebuild(scene, strategy, options); }

void DecalSet::rebuild(const Scene& scene, const Strategy& strategy, const LookupOptions& options)
{
    scene_ = &scene;
    Stopwatch clock;
    const std::vector<Decal>& decals = scene.decals;
    const std::size_t n = decals.size();
    // One pass over the (208-byte) Decal records in their own order: blend
    // key and world box, so that the sort and the entry set read only
    // compact arrays.
    PodBuffer<BlendRank>& rank = rank_;
    PodBuffer<Box>& boxes = boxes_;
    rank.resize(n);
    boxes.resize(n);
    tbb::task_arena arena(options.hbig.threads == 0 ? tbb::task_arena::automatic : int(options.hbig.threads));
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                rank[i] = {blend_key(decals[i]), std::uint32_t(i)};
                boxes[i] = decals[i].bounds;
            }
        });
    });
    // Blend order: ascending order, ties in node order (loaded scenes mostly come so).
    if (!std::is_sorted(rank.begin(), rank.end())) radix_sort(rank);
    PodBuffer<std::uint32_t>& order = order_;
    order.resize(n);
    for (std::size_t k = 0; k < n; ++k) order[k] = rank[k].decal;
    const double ranking_ms = clock.ms();
    entries_.rebuild({boxes.data(), n}, {order.data(), n}, {scene.bounds, !scene.meshes.empty()}, strategy, options);
    clock.restart();
    tests_.resize(entries_.size());
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tests_.size(), kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t e = r.begin(); e != r.end(); ++e) {
                const Decal& d = decals[entries_.item(std::uint32_t(e))];
                const glm::mat4& m = d.world_to_local;
                tests_[e] = {glm::vec3(m[0]), glm::vec3(m[1]), glm::vec3(m[2]), glm::vec3(m[3]), d.projector_axis};
            }
        });
    });
    prepare_ms_ = ranking_ms + entries_.prepare_ms() + clock.ms();
}

DecalQuery DecalSet::apply(glm::vec3 p, glm::vec3 n, std::vector<std::uint32_t>& scratch, DecalSurface& surface) const
{
    thread_local std::vector<std::uint32_t> candidates;
    const std::uint32_t dropped = entries_.candidates(Vec3{p.x, p.y, p.z}, candidates);
    DecalQuery q = apply_candidates(p, n, candidates, scratch, surface);
    q.dropped = dropped;
    return q;
}

DecalQuery DecalSet::apply(glm::vec3 p, glm::vec3 n, CandidateCache& cache, std::vector<std::uint32_t>& kept, DecalSurface& surface) const
{
    std::uint32_t dropped = 0;
    const std::vector<std::uint32_t>& candidates = entries_.candidates(Vec3{p.x, p.y, p.z}, cache, &dropped);
    DecalQuery q = apply_candidates(p, n, candidates, kept, surface);
    q.dropped = dropped;
    return q;
}

DecalQuery DecalSet::apply_candidates(glm::vec3 p, glm::vec3 n, std::span<const std::uint32_t> candidates, std::vector<std::uint32_t>& kept,
                                      DecalSurface& surface) const
{
    DecalQuery q;
    const Vec3 v{p.x, p.y, p.z};
    q.candidates = std::uint32_t(candidates.size());
    // The decals that apply, tested in the strategy's order, then sorted,
    // since entry order is blend order (the same for every strategy), and
    // blended. Sorting what applies, not every candidate, is most of a
    // decal lookup's saving.
    kept.clear();
    // Every load below misses the cache in random order: asked for at once, the misses overlap.
    for (std::uint32_t e : candidates) {
        entries_.prefetch(e);
        __builtin_prefetch(&tests_[e]);
    }
    for (std::uint32_t e : candidates) {
        if (!entries_.contains(e, v)) continue;
        const DecalTest& t = tests_[e];
        // Decal::faces and Decal::inside(Decal::to_local), from the entry's line.
        if (!(glm::dot(n, t.axis) > 0.0f) || !Decal::inside(t.to_local(p))) continue;
        kept.push_back(e);
        // The blend reads the Decal record (208 bytes): its lines, ahead of the sort.
        const char* d = reinterpret_cast<const char*>(&scene_->decals[entries_.item(e)]);
        for (std::size_t line = 0; line < sizeof(Decal); line += 64) __builtin_prefetch(d + line);
    }
    std::sort(kept.begin(), kept.end());
    for (std::uint32_t e : kept) {
        const Decal& d = scene_->decals[entries_.item(e)];
        blend(d, d.to_local(p), surface);
    }
    q.applied = std::uint32_t(kept.size());
    return q;
}

void DecalSet::blend(const Decal& d, glm::vec3 local, DecalSurface& s) const
{
    glm::vec4 c = d.base_color;
    if (d.base_color_texture >= 0) {
        const glm::vec2 uv = Decal::uv(local);
        c *= scene_->textures[std::size_t(d.base_color_texture)].sample(d.has_uv_transform ? glm::vec2(d.uv_transform * glm::vec3(uv, 1.0f)) : uv);
    }
    const float alpha = std::clamp(c.a, 0.0f, 1.0f);
    s.base_color = glm::mix(s.base_color, glm::vec3(c), alpha);
    if (d.roughness) s.roughness = glm::mix(s.roughness, *d.roughness, alpha);
    if (d.metallic) s.metallic = glm::mix(s.metallic, *d.metallic, alpha);
}

std::unique_ptr<DecalSet> make_decal_set(const Scene& scene, const Strategy& strategy, const LookupOptions& options)
{
    if (scene.decals.empty()) return nullptr;
    return std::make_unique<DecalSet>(scene, strategy, options);
}

}  // namespace hbig

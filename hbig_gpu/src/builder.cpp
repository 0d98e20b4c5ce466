// builder.cpp - the GPU build of the HBIG (DESIGN.md §4): pipelines once,
// buffers grown on demand, then per build one command buffer that reads
// top-down: upload, morton, sort, ranges, bitmask, hierarchy, readback.
// Each axis's bitmask and hierarchy live in one or more parts (runs of
// slabs), each in buffers of its own within maxStorageBufferRange and
// maxMemoryAllocationSize, bound by a descriptor set of its own and written
// by a dispatch of its own.
#include <hbig/stopwatch.h>

#include "params.h"
#include "shaders.h"
#include "vk.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numeric>
#include <sstream>
#include <vector>

namespace hbig {
namespace {

namespace g = hbig::gpu;


/// Timestamp slots of one build.
enum Stamp : std::uint32_t {
    kUploadBegin,
    kUploadEnd,
    kSortBegin,
    kSortEnd,
    kRangesEnd,
    kBitmaskEnd,
    kHierarchyEnd,
    kReadbackBegin,
    kReadbackEnd,
    kStampCount
};

/// Indices of the device buffers in the binding table (params.h).
enum BufferId : std::uint32_t {
    kBoxes,
    kKeysA,
    kValuesA,
    kKeysB,
    kValuesB,
    kCounts,
    kScratch,
    kRanges,
    kBufferCount
};

/// The sort ends in B after an odd number of passes: `order` lives there, and
/// sets[kOrderParity][*] bind it as kBindValuesIn for the ranges step.
constexpr std::uint32_t kOrderParity = g::kSortPasses % 2;
constexpr BufferId kOrder = kOrderParity ? kValuesB : kValuesA;

/// A buffer and its own memory; mapped when host-visible.
struct DeviceBuffer {
    vk::Buffer buffer;
    vk::Memory memory;
    VkDeviceSize capacity = 0;
    void* mapped = nullptr;
};

/// Slabs [slab_begin, slab_begin + slab_count) of one axis: their bitmask
/// and hierarchy words, the host-visible twins the staging path reads them
/// back through, and the descriptor set that binds them (with the shared
/// buffers of parity 0) as kBindBitmask and kBindHierarchy.
struct AxisPart {
    std::uint32_t axis = 0, slab_begin = 0, slab_count = 0;
    DeviceBuffer bitmask, hierarchy;
    DeviceBuffer bitmask_staging, hierarchy_staging;
    VkDescriptorSet set = VK_NULL_HANDLE;
};

/// How an axis is split: `per_axis` parts of `slabs` slabs (the last of an
/// axis has the rest), every part's bitmask within `limit` bytes.
struct PartPlan {
    std::uint32_t per_axis = 1, slabs = 0;
};

/// The fewest equal parts whose bitmask rows fit `limit` bytes each; 0
/// parts when a single slab row does not fit.
PartPlan plan_parts(const GridLayout& L, double limit)
{
    const double row_bytes = double(L.row_words()) * sizeof(std::uint32_t);
    const double fit = std::floor(limit / row_bytes);
    if (fit < 1) return {0, 0};
    const auto max_slabs = std::uint32_t(std::min<double>(fit, L.resolution));
    PartPlan plan;
    plan.per_axis = (L.resolution + max_slabs - 1) / max_slabs;
    plan.slabs = (L.resolution + plan.per_axis - 1) / plan.per_axis;
    return plan;
}

}  // namespace

struct GpuBuilder::Impl {
    GpuContext& context;
    GpuContext::Impl& c;
    VkDevice device;

    vk::DescriptorSetLayout set_layout;
    vk::PipelineLayout pipeline_layout;
    std::array<vk::Pipeline, g::kShaderCount> pipelines;
    vk::DescriptorPool descriptor_pool;
    std::uint32_t pool_sets = 0;
    // sets[parity]: parity 0 reads A and writes B, parity 1 the reverse (the
    // bitmask and hierarchy bindings, unused by those steps, show part 0).
    VkDescriptorSet sets[2] = {};
    vk::CommandPool command_pool;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    vk::Fence fence;
    vk::QueryPool queries;

    std::array<DeviceBuffer, kBufferCount> buffers;
    std::vector<AxisPart> parts;  // axis-major, then by slab
    DeviceBuffer upload_staging, order_staging;
    bool sets_dirty = true;
    std::uint32_t sweep_chunk = 64;

    GpuTimings timings;
    double pipeline_ms = 0;

    explicit Impl(GpuContext& ctx) : context(ctx), c(ctx.impl()), device(c.vk.device) {}

    // --- set-up, once ---------------------------------------------------
    void create_layouts();
    void create_pipelines();
    void create_commands();

    // --- buffers --------------------------------------------------------
    std::uint32_t memory_type(std::uint32_t bits, VkMemoryPropertyFlags want) const;
    void ensure(DeviceBuffer& b, VkDeviceSize bytes, bool host_access, bool prefer_cached);
    void check_limits(const GridLayout& L) const;
    double limit() const;
    void ensure_buffers(const GridLayout& L, bool staging);
    bool all_mapped() const;
    void allocate_sets();
    void write_sets();

    // --- recording helpers ----------------------------------------------
    void bind(g::Shader s, VkDescriptorSet set);
    template <class P>
    void push(const P& params);
    void dispatch(std::uint32_t groups);
    void barrier(VkPipelineStageFlags src = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                 VkAccessFlags src_access = VK_ACCESS_SHADER_WRITE_BIT,
                 VkPipelineStageFlags dst = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                 VkAccessFlags dst_access = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
    void stamp(Stamp s);
    std::uint32_t groups_x(std::uint32_t groups) const;

    // --- the steps of a build -------------------------------------------
    double upload(std::span<const Box> entries, bool staging);
    void record_upload_copy(std::size_t n);
    void record_morton(std::uint32_t n);
    void record_sort(std::uint32_t n);
    void record_ranges(const GridLayout& L, const Box& bounds, Vec3 inv);
    void record_bitmask(const GridLayout& L, BitmaskKernel kernel, bool hierarchy_in_sweep);
    void record_hierarchy(const GridLayout& L, bool done_in_sweep);
    void record_readback_copy(const GridLayout& L);
    void submit();
    double readback(Grid& grid, bool staging);
    void read_timestamps(bool staging);

    void build(std::span<const Box> entries, const BuildOptions& options, Grid& grid, const GpuBuildOptions& gpu);
};

// --- set-up --------------------------------------------------------------

void GpuBuilder::Impl::create_layouts()
{
    std::array<VkDescriptorSetLayoutBinding, g::kBindingCount> bindings{};
    for (std::uint32_t i = 0; i < g::kBindingCount; ++i) {
        bindings[i].binding = i;
        bindings[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        bindings[i].descriptorCount = 1;
        bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    auto sl = vk::make<VkDescriptorSetLayoutCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO);
    sl.bindingCount = g::kBindingCount;
    sl.pBindings = bindings.data();
    VkDescriptorSetLayout set = VK_NULL_HANDLE;
    HBIG_VK_CHECK(vkCreateDescriptorSetLayout(device, &sl, nullptr, &set));
    set_layout = {device, set};

    // One push-constant range large enough for every params struct.
    const std::uint32_t push_bytes = std::uint32_t(std::max(
        {sizeof(g::MortonParams), sizeof(g::SortParams), sizeof(g::RangesParams), sizeof(g::AxisParams)}));
    VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes};
    auto pl = vk::make<VkPipelineLayoutCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO);
    pl.setLayoutCount = 1;
    pl.pSetLayouts = &set;
    pl.pushConstantRangeCount = 1;
    pl.pPushConstantRanges = &range;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    HBIG_VK_CHECK(vkCreatePipelineLayout(device, &pl, nullptr, &layout));
    pipeline_layout = {device, layout};

}

/// Two parity sets and one per part, from a pool that is replaced (freeing
/// every set) when the parts outgrow it.
void GpuBuilder::Impl::allocate_sets()
{
    const auto need = std::uint32_t(2 + parts.size());
    if (need > pool_sets) {
        descriptor_pool.reset();
        const std::uint32_t capacity = std::max(need, 8u);
        VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, capacity * g::kBindingCount};
        auto dp = vk::make<VkDescriptorPoolCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO);
        dp.maxSets = capacity;
        dp.poolSizeCount = 1;
        dp.pPoolSizes = &size;
        VkDescriptorPool pool = VK_NULL_HANDLE;
        HBIG_VK_CHECK(vkCreateDescriptorPool(device, &dp, nullptr, &pool));
        descriptor_pool = {device, pool};
        pool_sets = capacity;
    } else {
        HBIG_VK_CHECK(vkResetDescriptorPool(device, descriptor_pool.get(), 0));
    }
    std::vector<VkDescriptorSetLayout> layouts(need, set_layout.get());
    std::vector<VkDescriptorSet> out(need);
    auto ai = vk::make<VkDescriptorSetAllocateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO);
    ai.descriptorPool = descriptor_pool.get();
    ai.descriptorSetCount = need;
    ai.pSetLayouts = layouts.data();
    HBIG_VK_CHECK(vkAllocateDescriptorSets(device, &ai, out.data()));
    sets[0] = out[0];
    sets[1] = out[1];
    for (std::size_t i = 0; i < parts.size(); ++i) parts[i].set = out[2 + i];
}

void GpuBuilder::Impl::create_pipelines()
{
    // The sweep's shared toggles: kSweepGroup columns of `chunk` slabs; use at
    // most half the device's shared memory, a power of two from 16 to 256.
    const std::uint32_t fit = c.info.max_shared_memory / (2u * g::kSweepGroup * 4u);
    sweep_chunk = 16;
    while (sweep_chunk * 2 <= std::min<std::uint32_t>(256, fit)) sweep_chunk *= 2;
    if (c.info.max_workgroup_invocations < g::kLinearGroup)
        throw GpuError("Vulkan device " + c.info.name + " allows only " +
                    std::to_string(c.info.max_workgroup_invocations) + " invocations per workgroup");

    const VkSpecializationMapEntry entry{0, 0, sizeof(std::uint32_t)};
    const VkSpecializationInfo spec{1, &entry, sizeof(std::uint32_t), &sweep_chunk};
    for (int i = 0; i < g::kShaderCount; ++i) {
        const auto s = g::Shader(i);
        const std::span<const std::uint32_t> code = g::spirv(s);
        auto mi = vk::make<VkShaderModuleCreateInfo>(VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO);
        mi.codeSize = code.size_bytes();
        mi.pCode = code.data();
        VkShaderModule m = VK_NULL_HANDLE;
        HBIG_VK_CHECK(vkCreateShaderModule(device, &mi, nullptr, &m));
        const vk::ShaderModule module(device, m);
        auto ci = vk::make<VkComputePipelineCreateInfo>(VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO);
        ci.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
        ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
        ci.stage.module = m;
        ci.stage.pName = "main";
        ci.stage.pSpecializationInfo = s == g::Shader::BitmaskSweep ? &spec : nullptr;
        ci.layout = pipeline_layout.get();
        VkPipeline p = VK_NULL_HANDLE;
        const VkResult r = vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &ci, nullptr, &p);
        if (r != VK_SUCCESS)
            throw GpuError(std::string("Vulkan: creating the pipeline of ") + g::shader_name(s) + " failed with " +
                        vk::result_name(r));
        pipelines[std::size_t(i)] = {device, p};
    }
}

void GpuBuilder::Impl::create_commands()
{
    auto pi = vk::make<VkCommandPoolCreateInfo>(VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO);
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pi.queueFamilyIndex = c.queue_family;
    VkCommandPool pool = VK_NULL_HANDLE;
    HBIG_VK_CHECK(vkCreateCommandPool(device, &pi, nullptr, &pool));
    command_pool = {device, pool};
    auto ai = vk::make<VkCommandBufferAllocateInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO);
    ai.commandPool = pool;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    HBIG_VK_CHECK(vkAllocateCommandBuffers(device, &ai, &cmd));  // freed with the pool
    auto fi = vk::make<VkFenceCreateInfo>(VK_STRUCTURE_TYPE_FENCE_CREATE_INFO);
    VkFence f = VK_NULL_HANDLE;
    HBIG_VK_CHECK(vkCreateFence(device, &fi, nullptr, &f));
    fence = {device, f};
    if (c.info.timestamps) {
        auto qi = vk::make<VkQueryPoolCreateInfo>(VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO);
        qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
        qi.queryCount = kStampCount;
        VkQueryPool q = VK_NULL_HANDLE;
        HBIG_VK_CHECK(vkCreateQueryPool(device, &qi, nullptr, &q));
        queries = {device, q};
    }
}

// --- buffers -------------------------------------------------------------

std::uint32_t GpuBuilder::Impl::memory_type(std::uint32_t bits, VkMemoryPropertyFlags want) const
{
    for (std::uint32_t i = 0; i < c.memory.memoryTypeCount; ++i)
        if ((bits & (1u << i)) && (c.memory.memoryTypes[i].propertyFlags & want) == want) return i;
    return UINT32_MAX;
}

/// Grows b to at least bytes (contents are not kept). host_access: mapped,
/// host-coherent memory; otherwise device-local, mapped too when the device
/// has unified memory.
void GpuBuilder::Impl::ensure(DeviceBuffer& b, VkDeviceSize bytes, bool host_access, bool prefer_cached)
{
    bytes = std::max<VkDeviceSize>(bytes, 16);  // Vulkan buffers cannot be empty
    if (b.capacity >= bytes) return;
    b.mapped = nullptr;
    b.buffer.reset();
    b.memory.reset();
    b.capacity = 0;
    sets_dirty = true;

    auto bi = vk::make<VkBufferCreateInfo>(VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO);
    bi.size = bytes;
    bi.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    VkBuffer buf = VK_NULL_HANDLE;
    HBIG_VK_CHECK(vkCreateBuffer(device, &bi, nullptr, &buf));
    b.buffer = {device, buf};
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device, buf, &req);
    const VkMemoryPropertyFlags visible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    std::uint32_t type = UINT32_MAX;
    if (host_access) {
        if (prefer_cached) type = memory_type(req.memoryTypeBits, visible | VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
        if (type == UINT32_MAX) type = memory_type(req.memoryTypeBits, visible);
    } else {
        type = memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | visible);
        if (type == UINT32_MAX) type = memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
        if (type == UINT32_MAX) type = memory_type(req.memoryTypeBits, 0);
    }
    if (type == UINT32_MAX) throw GpuError("Vulkan device " + c.info.name + " has no memory type for a buffer");
    auto mi = vk::make<VkMemoryAllocateInfo>(VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO);
    mi.allocationSize = req.size;
    mi.memoryTypeIndex = type;
    VkDeviceMemory mem = VK_NULL_HANDLE;
    const VkResult r = vkAllocateMemory(device, &mi, nullptr, &mem);
    if (r != VK_SUCCESS)
        throw GpuError("Vulkan device " + c.info.name + " cannot allocate a buffer of " + mib_string(double(req.size)) +
                    " (" + vk::result_name(r) + ")");
    b.memory = {device, mem};
    HBIG_VK_CHECK(vkBindBufferMemory(device, buf, mem, 0));
    if ((c.memory.memoryTypes[type].propertyFlags & visible) == visible)
        HBIG_VK_CHECK(vkMapMemory(device, mem, 0, VK_WHOLE_SIZE, 0, &b.mapped));
    b.capacity = bytes;
}

/// The largest buffer the builder binds: maxStorageBufferRange, and
/// maxMemoryAllocationSize where that is smaller.
double GpuBuilder::Impl::limit() const
{
    const double range = double(c.info.max_storage_buffer_range);
    return c.info.max_allocation > 0 ? std::min(range, double(c.info.max_allocation)) : range;
}

/// Refuses, naming the sizes, a build whose unsplittable buffers exceed the
/// device limits: the per-entry buffers, or a single slab row of the bitmask
/// (a part holds at least one). The per-axis bitmask and hierarchy split.
void GpuBuilder::Impl::check_limits(const GridLayout& L) const
{
    const double n = L.entries;
    const struct {
        const char* what;
        double bytes;
    } need[] = {
        {"entry-box", n * 24.0},
        {"slab-range", n * 12.0},
        {"bitmask slab row", double(L.row_words()) * 4.0},
    };
    const double range = double(c.info.max_storage_buffer_range);
    const double alloc = c.info.max_allocation > 0 ? double(c.info.max_allocation) : range;
    for (const auto& b : need) {
        if (b.bytes > limit())
            throw GpuError("GPU build of " + std::to_string(L.entries) + " entries needs a " + b.what + " buffer of " +
                        mib_string(b.bytes) + ", more than " + c.info.name + " allows (maxStorageBufferRange " +
                        mib_string(range) + ", maxMemoryAllocationSize " + mib_string(alloc) +
                        "); build on the CPU (--build cpu)");
    }
}

void GpuBuilder::Impl::ensure_buffers(const GridLayout& L, bool staging)
{
    const VkDeviceSize n = L.entries, u = sizeof(std::uint32_t);
    const VkDeviceSize blocks = (n + g::kSortBlock - 1) / g::kSortBlock;
    ensure(buffers[kBoxes], n * 6 * u, false, false);
    for (BufferId id : {kKeysA, kValuesA, kKeysB, kValuesB}) ensure(buffers[id], n * u, false, false);
    ensure(buffers[kCounts], blocks * g::kSortBins * u, false, false);
    ensure(buffers[kScratch], g::kScratchWords * u, false, false);
    ensure(buffers[kRanges], 3 * n * u, false, false);

    const PartPlan plan = plan_parts(L, limit());  // check_limits made sure a row fits
    if (parts.size() != 3 * plan.per_axis) {
        parts.resize(3 * plan.per_axis);  // kept parts keep their buffers
        sets_dirty = true;
    }
    for (std::uint32_t a = 0; a < 3; ++a)
        for (std::uint32_t k = 0; k < plan.per_axis; ++k) {
            AxisPart& part = parts[a * plan.per_axis + k];
            part.axis = a;
            part.slab_begin = k * plan.slabs;
            part.slab_count = std::min(plan.slabs, L.resolution - part.slab_begin);
            const VkDeviceSize rows = part.slab_count;
            ensure(part.bitmask, rows * L.row_words() * u, false, false);
            ensure(part.hierarchy, rows * L.unit_row_words() * u, false, false);
            if (staging) {
                ensure(part.bitmask_staging, rows * L.row_words() * u, true, true);
                ensure(part.hierarchy_staging, rows * L.unit_row_words() * u, true, true);
            }
        }
    if (staging) {
        ensure(upload_staging, n * 6 * u, true, false);
        ensure(order_staging, n * u, true, true);
    }
    if (sets_dirty) {
        allocate_sets();
        write_sets();
    }
}

bool GpuBuilder::Impl::all_mapped() const
{
    return std::all_of(buffers.begin(), buffers.end(), [](const DeviceBuffer& b) { return b.mapped; }) &&
           std::all_of(parts.begin(), parts.end(),
                       [](const AxisPart& p) { return p.bitmask.mapped && p.hierarchy.mapped; });
}

void GpuBuilder::Impl::write_sets()
{
    const std::size_t count = (2 + parts.size()) * g::kBindingCount;
    std::vector<VkDescriptorBufferInfo> infos(count);
    std::vector<VkWriteDescriptorSet> writes(count);
    std::size_t w = 0;
    auto write = [&](VkDescriptorSet set, std::uint32_t parity, const AxisPart& part) {
        const std::uint32_t in_keys = parity ? kKeysB : kKeysA, in_values = parity ? kValuesB : kValuesA;
        const std::uint32_t out_keys = parity ? kKeysA : kKeysB, out_values = parity ? kValuesA : kValuesB;
        const VkBuffer table[g::kBindingCount] = {
            buffers[kBoxes].buffer.get(),   buffers[in_keys].buffer.get(), buffers[in_values].buffer.get(),
            buffers[out_keys].buffer.get(), buffers[out_values].buffer.get(), buffers[kCounts].buffer.get(),
            buffers[kScratch].buffer.get(), buffers[kRanges].buffer.get(), part.bitmask.buffer.get(),
            part.hierarchy.buffer.get()};
        for (std::uint32_t b = 0; b < g::kBindingCount; ++b, ++w) {
            infos[w] = {table[b], 0, VK_WHOLE_SIZE};
            writes[w] = vk::make<VkWriteDescriptorSet>(VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET);
            writes[w].dstSet = set;
            writes[w].dstBinding = b;
            writes[w].descriptorCount = 1;
            writes[w].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
            writes[w].pBufferInfo = &infos[w];
        }
    };
    for (std::uint32_t parity = 0; parity < 2; ++parity) write(sets[parity], parity, parts.front());
    for (const AxisPart& part : parts) write(part.set, 0, part);
    vkUpdateDescriptorSets(device, std::uint32_t(w), writes.data(), 0, nullptr);
    sets_dirty = false;
}

// --- recording helpers -------------------------------------------------------

void GpuBuilder::Impl::bind(g::Shader s, VkDescriptorSet set)
{
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipelines[std::size_t(s)].get());
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_layout.get(), 0, 1, &set, 0, nullptr);
}

template <class P>
void GpuBuilder::Impl::push(const P& params)
{
    vkCmdPushConstants(cmd, pipeline_layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(P), &params);
}

std::uint32_t GpuBuilder::Impl::groups_x(std::uint32_t groups) const
{
    return std::max<std::uint32_t>(1, std::min(groups, c.info.max_workgroup_count_x));
}

/// Dispatches `groups` workgroups, folded into y beyond maxComputeWorkGroupCount[0].
void GpuBuilder::Impl::dispatch(std::uint32_t groups)
{
    if (groups == 0) return;
    const std::uint32_t x = groups_x(groups);
    const std::uint32_t y = (groups + x - 1) / x;
    if (y > c.info.max_workgroup_count_y)
        throw GpuError("a dispatch of " + std::to_string(groups) + " workgroups exceeds the limits of " + c.info.name);
    vkCmdDispatch(cmd, x, y, 1);
}

void GpuBuilder::Impl::barrier(VkPipelineStageFlags src, VkAccessFlags src_access, VkPipelineStageFlags dst,
                               VkAccessFlags dst_access)
{
    auto mb = vk::make<VkMemoryBarrier>(VK_STRUCTURE_TYPE_MEMORY_BARRIER);
    mb.srcAccessMask = src_access;
    mb.dstAccessMask = dst_access;
    vkCmdPipelineBarrier(cmd, src, dst, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

void GpuBuilder::Impl::stamp(Stamp s)
{
    if (queries) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries.get(), s);
}

// --- the steps -----------------------------------------------------------------

/// Copies the boxes (lo.xyz, hi.xyz as 6 floats) into mapped memory.
double GpuBuilder::Impl::upload(std::span<const Box> entries, bool staging)
{
    static_assert(sizeof(Box) == 6 * sizeof(float), "Box must be six packed floats");
    const Stopwatch t0;
    void* dst = staging ? upload_staging.mapped : buffers[kBoxes].mapped;
    std::memcpy(dst, entries.data(), entries.size_bytes());
    return t0.ms();
}

void GpuBuilder::Impl::record_upload_copy(std::size_t n)
{
    const VkBufferCopy region{0, 0, n * sizeof(Box)};
    vkCmdCopyBuffer(cmd, upload_staging.buffer.get(), buffers[kBoxes].buffer.get(), 1, &region);
}

/// Centroid bounds (reduced on the device), the Morton scale, the keys.
void GpuBuilder::Impl::record_morton(std::uint32_t n)
{
    const VkBuffer scratch = buffers[kScratch].buffer.get();
    vkCmdFillBuffer(cmd, scratch, 0, 3 * sizeof(std::uint32_t), 0xffffffffu);
    vkCmdFillBuffer(cmd, scratch, 3 * sizeof(std::uint32_t), 3 * sizeof(std::uint32_t), 0u);
    barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
    const std::uint32_t groups = (n + g::kLinearGroup - 1) / g::kLinearGroup;
    const std::uint32_t per_group = g::kLinearGroup * g::kBoundsItems;
    const g::MortonParams bp{n, (n + per_group - 1) / per_group};
    bind(g::Shader::CentroidBounds, sets[0]);
    push(bp);
    dispatch(bp.groups);
    barrier();
    bind(g::Shader::MortonScale, sets[0]);
    dispatch(1);
    barrier();
    bind(g::Shader::Morton, sets[0]);
    push(g::MortonParams{n, groups});
    dispatch(groups);
    barrier();
}

/// Stable LSD radix sort of (key, index) pairs; the result lands in kOrder.
void GpuBuilder::Impl::record_sort(std::uint32_t n)
{
    const std::uint32_t blocks = (n + g::kSortBlock - 1) / g::kSortBlock;
    for (std::uint32_t pass = 0; pass < g::kSortPasses; ++pass) {
        const VkDescriptorSet set = sets[pass % 2];
        const std::uint32_t flags = (pass == 0 ? g::kSortFirstPass : 0u) |
                                    (pass + 1 == g::kSortPasses ? g::kSortLastPass : 0u);
        const g::SortParams sp{n, pass * g::kSortDigitBits, blocks, blocks, flags};
        bind(g::Shader::SortCount, set);
        push(sp);
        dispatch(blocks);
        barrier();
        bind(g::Shader::SortScan, set);
        push(sp);
        dispatch(1);
        barrier();
        bind(g::Shader::SortScatter, set);
        push(sp);
        dispatch(blocks);
        barrier();
    }
}

void GpuBuilder::Impl::record_ranges(const GridLayout& L, const Box& b, Vec3 inv)
{
    const std::uint32_t groups = (L.entries + g::kLinearGroup - 1) / g::kLinearGroup;
    const g::RangesParams rp{L.entries, L.resolution, L.sorted ? 1u : 0u, groups,
                             b.lo.x,    b.lo.y,       b.lo.z,             b.hi.x,
                             b.hi.y,    b.hi.z,       inv.x,              inv.y,
                             inv.z};
    bind(g::Shader::Ranges, sets[kOrderParity]);
    push(rp);
    dispatch(groups);
    barrier();
}

namespace {
g::AxisParams axis_params(const GridLayout& L, const AxisPart& part, std::uint32_t groups)
{
    return {L.entries, L.resolution, part.axis, L.sectors, std::uint32_t(L.unit_row_words()), groups,
            part.slab_begin, part.slab_count};
}
}  // namespace

void GpuBuilder::Impl::record_bitmask(const GridLayout& L, BitmaskKernel kernel, bool hierarchy_in_sweep)
{
    const bool fused = kernel == BitmaskKernel::Sweep && hierarchy_in_sweep && L.hierarchy;
    if (fused) {
        // The sweep ORs the hierarchy bits in: start from zero.
        for (const AxisPart& part : parts) {
            const VkDeviceSize bytes = VkDeviceSize(part.slab_count) * L.unit_row_words() * sizeof(std::uint32_t);
            vkCmdFillBuffer(cmd, part.hierarchy.buffer.get(), 0, bytes, 0u);
        }
        barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
    }
    for (const AxisPart& part : parts) {
        if (kernel == BitmaskKernel::Paper) {
            const std::uint32_t slab_blocks = (part.slab_count + g::kPaperSlabs - 1) / g::kPaperSlabs;
            const std::uint64_t groups = std::uint64_t(slab_blocks) * L.sectors;
            bind(g::Shader::BitmaskPaper, part.set);
            push(axis_params(L, part, std::uint32_t(groups)));
            dispatch(std::uint32_t(groups));
        } else {
            const std::uint64_t columns = (L.row_words() + g::kSweepGroup - 1) / g::kSweepGroup;
            const std::uint64_t segments = (part.slab_count + g::kSweepSegment - 1) / g::kSweepSegment;
            const auto groups = std::uint32_t(columns * segments);
            bind(g::Shader::BitmaskSweep, part.set);
            g::AxisParams ap = axis_params(L, part, groups);
            if (!fused) ap.unit_words = 0;  // tells the sweep to leave the hierarchy alone
            push(ap);
            dispatch(groups);
        }
    }
    barrier();
}

void GpuBuilder::Impl::record_hierarchy(const GridLayout& L, bool done_in_sweep)
{
    if (!L.hierarchy || done_in_sweep) return;
    for (const AxisPart& part : parts) {
        const std::uint64_t words = std::uint64_t(part.slab_count) * L.unit_row_words();
        const std::uint32_t groups = std::uint32_t((words + g::kLinearGroup - 1) / g::kLinearGroup);
        bind(g::Shader::Hierarchy, part.set);
        push(axis_params(L, part, groups));
        dispatch(groups);
    }
    barrier();
}

/// Staging path: order, and every part's bitmask and hierarchy, into their
/// host-visible twins.
void GpuBuilder::Impl::record_readback_copy(const GridLayout& L)
{
    barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
            VK_ACCESS_TRANSFER_READ_BIT);
    const VkDeviceSize u = sizeof(std::uint32_t);
    auto copy = [&](const DeviceBuffer& from, const DeviceBuffer& to, VkDeviceSize bytes) {
        if (bytes == 0) return;
        const VkBufferCopy region{0, 0, bytes};
        vkCmdCopyBuffer(cmd, from.buffer.get(), to.buffer.get(), 1, &region);
    };
    if (L.sorted) copy(buffers[kOrder], order_staging, L.entries * u);
    for (const AxisPart& part : parts) {
        copy(part.bitmask, part.bitmask_staging, VkDeviceSize(part.slab_count) * L.row_words() * u);
        copy(part.hierarchy, part.hierarchy_staging, VkDeviceSize(part.slab_count) * L.unit_row_words() * u);
    }
}

void GpuBuilder::Impl::submit()
{
    const VkFence f = fence.get();
    HBIG_VK_CHECK(vkResetFences(device, 1, &f));
    auto si = vk::make<VkSubmitInfo>(VK_STRUCTURE_TYPE_SUBMIT_INFO);
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd;
    HBIG_VK_CHECK(vkQueueSubmit(c.queue, 1, &si, f));
    HBIG_VK_CHECK(vkWaitForFences(device, 1, &f, VK_TRUE, UINT64_MAX));
}

/// Copies order, bitmask and hierarchy from mapped memory into the grid.
double GpuBuilder::Impl::readback(Grid& grid, bool staging)
{
    const Stopwatch t0;
    const GridLayout& L = grid.layout();
    const std::size_t u = sizeof(std::uint32_t);
    const std::size_t row = L.row_words(), unit_row = L.unit_row_words();
    std::span<std::uint32_t> order = grid.order_words(), bitmask = grid.bitmask_words(),
                             hierarchy = grid.hierarchy_words();
    auto words = [&](const DeviceBuffer& device_buffer, const DeviceBuffer& staged) {
        return static_cast<const std::uint32_t*>(staging ? staged.mapped : device_buffer.mapped);
    };
    if (L.sorted)
        std::memcpy(order.data(), words(buffers[kOrder], order_staging), order.size() * u);
    else
        std::iota(order.begin(), order.end(), 0u);
    for (const AxisPart& part : parts) {
        // Slab s of axis a starts at word (a R + s) * row in the grid (axis-major, then slab).
        const std::size_t first = std::size_t(part.axis) * L.resolution + part.slab_begin;
        std::memcpy(bitmask.data() + first * row, words(part.bitmask, part.bitmask_staging),
                    part.slab_count * row * u);
        if (unit_row > 0)
            std::memcpy(hierarchy.data() + first * unit_row, words(part.hierarchy, part.hierarchy_staging),
                        part.slab_count * unit_row * u);
    }
    return t0.ms();
}

void GpuBuilder::Impl::read_timestamps(bool staging)
{
    timings.sort_ms = timings.ranges_ms = timings.bitmask_ms = timings.hierarchy_ms = timings.device_ms = 0;
    if (!queries) return;
    std::array<std::uint64_t, kStampCount> t{};
    HBIG_VK_CHECK(vkGetQueryPoolResults(device, queries.get(), 0, kStampCount, sizeof(t), t.data(),
                                        sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    const std::uint64_t mask = c.timestamp_bits >= 64 ? ~0ull : ((1ull << c.timestamp_bits) - 1);
    auto ms = [&](Stamp a, Stamp b) { return double((t[b] - t[a]) & mask) * c.timestamp_period_ns * 1e-6; };
    timings.sort_ms = ms(kSortBegin, kSortEnd);
    timings.ranges_ms = ms(kSortEnd, kRangesEnd);
    timings.bitmask_ms = ms(kRangesEnd, kBitmaskEnd);
    timings.hierarchy_ms = ms(kBitmaskEnd, kHierarchyEnd);
    timings.device_ms = ms(kSortBegin, kHierarchyEnd);
    if (staging) {
        timings.upload_ms += ms(kUploadBegin, kUploadEnd);
        timings.readback_ms += ms(kReadbackBegin, kReadbackEnd);
    }
}

void GpuBuilder::Impl::build(std::span<const Box> entries, const BuildOptions& options, Grid& grid,
                             const GpuBuildOptions& gpu)
{
    const Stopwatch t0;
    timings = {};
    validate_entries(entries);
    const std::size_t n = entries.size();
    const GridLayout L =
        make_layout(n, options.resolution, resolve(options.sort, n), resolve(options.hierarchy, n));
    check_limits(L);
    const Box bounds = resolve_bounds(entries, options.bounds, L.resolution);
    const Vec3 inv = inverse_extent(bounds, L.resolution);
    try {
        grid.reset(L, bounds);
    } catch (const std::bad_alloc&) {
        throw Error("cannot allocate " + mib_string(double(L.bytes())) + " for the HBIG of " + std::to_string(n) +
                    " entries at resolution " + std::to_string(L.resolution));
    }
    if (n == 0) {  // nothing to build: every array is empty
        timings.total_ms = t0.ms();
        return;
    }
    timings.prepare_ms = t0.ms();
    bool staging = gpu.force_staging || !c.info.unified_memory;
    ensure_buffers(L, staging);
    if (!staging && !all_mapped()) {
        staging = true;  // some buffer landed in memory the host cannot map
        ensure_buffers(L, staging);
    }
    timings.axis_parts = std::uint32_t(parts.size() / 3);
    timings.upload_ms = upload(entries, staging);

    HBIG_VK_CHECK(vkResetCommandBuffer(cmd, 0));
    auto bi = vk::make<VkCommandBufferBeginInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO);
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    HBIG_VK_CHECK(vkBeginCommandBuffer(cmd, &bi));
    if (queries) vkCmdResetQueryPool(cmd, queries.get(), 0, kStampCount);
    stamp(kUploadBegin);
    if (staging) {
        record_upload_copy(n);
        barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
    }
    stamp(kUploadEnd);
    stamp(kSortBegin);
    if (L.sorted) {
        record_morton(L.entries);
        record_sort(L.entries);
    }
    stamp(kSortEnd);
    record_ranges(L, bounds, inv);
    stamp(kRangesEnd);
    record_bitmask(L, gpu.bitmask, gpu.hierarchy_in_sweep);
    stamp(kBitmaskEnd);
    record_hierarchy(L, gpu.bitmask == BitmaskKernel::Sweep && gpu.hierarchy_in_sweep);
    stamp(kHierarchyEnd);
    stamp(kReadbackBegin);
    if (staging) {
        record_readback_copy(L);
        barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                VK_ACCESS_HOST_READ_BIT);
    } else {
        barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                VK_ACCESS_HOST_READ_BIT);
    }
    stamp(kReadbackEnd);
    HBIG_VK_CHECK(vkEndCommandBuffer(cmd));
    const Stopwatch t_submit;
    submit();
    timings.submit_ms = t_submit.ms();

    timings.readback_ms = readback(grid, staging);
    read_timestamps(staging);
    timings.total_ms = t0.ms();
}

// --- public API ------------------------------------------------------------------

GpuBuilder::GpuBuilder(GpuContext& context) : impl_(std::make_unique<Impl>(context))
{
    const Stopwatch t0;
    impl_->create_layouts();
    impl_->create_pipelines();
    impl_->create_commands();
    // One small build runs every pipeline once: drivers (lavapipe among them)
    // finish compiling and start their threads on first use, which would
    // otherwise land in the first real build's step times.
    // Within the per-entry buffers' limit (a capped range may be small).
    std::vector<Box> warm(std::min<std::size_t>(2 * g::kSortBlock, std::size_t(impl_->limit() / sizeof(Box))));
    for (std::size_t i = 0; i < warm.size(); ++i) {
        const float x = float(i % 37), y = float(i % 11), z = float(i % 5);
        warm[i] = {{x, y, z}, {x + 1.5f, y + 2.5f, z + 0.5f}};
    }
    BuildOptions o;
    o.resolution = 64;
    o.sort = o.hierarchy = Toggle::On;
    Grid scratch;
    for (BitmaskKernel k : {BitmaskKernel::Paper, BitmaskKernel::Sweep}) {
        GpuBuildOptions gpu;
        gpu.bitmask = k;
        gpu.hierarchy_in_sweep = k == BitmaskKernel::Sweep;
        impl_->build(warm, o, scratch, gpu);
    }
    impl_->timings = {};
    impl_->pipeline_ms = t0.ms();
}

GpuBuilder::~GpuBuilder() = default;

void GpuBuilder::build(std::span<const Box> entries, const BuildOptions& options, Grid& grid,
                       const GpuBuildOptions& gpu)
{
    impl_->build(entries, options, grid, gpu);
}

Grid GpuBuilder::build(std::span<const Box> entries, const BuildOptions& options, const GpuBuildOptions& gpu)
{
    Grid grid;
    impl_->build(entries, options, grid, gpu);
    return grid;
}

const GpuTimings& GpuBuilder::timings() const { return impl_->timings; }
double GpuBuilder::pipeline_ms() const { return impl_->pipeline_ms; }
GpuContext& GpuBuilder::context() { return impl_->context; }

}  // namespace hbig

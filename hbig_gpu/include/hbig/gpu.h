// hbig/gpu.h - the Vulkan compute builder of the HBIG (DESIGN.md §4).
//
// A GpuContext owns the Vulkan instance, the chosen device and its compute
// queue; a GpuBuilder owns the pipelines (created once) and the device
// buffers (grown as needed, reused across builds). A build runs the four
// steps of the paper - Morton keys and a stable radix sort, slab ranges, the
// bitmask, the hierarchy - and reads the words back into an hbig::Grid that
// is byte-identical to the CPU mirror's (Grid::build) for the same input and
// options, so every query, test and tool takes either.
//
//     hbig::GpuContext context;              // HBIG_VK_DEVICE or the first device
//     hbig::GpuBuilder builder(context);     // pipelines, once
//     hbig::Grid grid;
//     builder.build(entries, options, grid); // again and again
//
// Errors throw hbig::Error; a machine without any Vulkan device throws
// GpuUnavailable (derived from Error) so callers can fall back to the CPU.
#ifndef HBIG_GPU_H
#define HBIG_GPU_H

#include <hbig/grid.h>

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace hbig {

/// No Vulkan loader, driver or device: the caller may build on the CPU instead.
class GpuUnavailable : public Error {
public:
    using Error::Error;
};

/// The GPU failed at run time, with valid input: a Vulkan call, a device
/// allocation, a device limit the build exceeds, a missing validation layer.
/// (Error itself stays for what the caller got wrong: invalid entries, a
/// device selector that names no device.) A RunError: exit status 1.
class GpuError : public RunError {
public:
    using RunError::RunError;
};

/// How to open a device.
struct GpuContextOptions {
    /// The device: an index into the list of physical devices, or a
    /// case-insensitive part of its name. Empty: the HBIG_VK_DEVICE
    /// environment variable, and without it the first device (discrete and
    /// integrated GPUs before virtual and CPU devices).
    std::string device;
    /// Enables VK_LAYER_KHRONOS_validation and a VK_EXT_debug_utils messenger
    /// (warnings and errors); throws Error when the layer is not installed.
    bool validation = false;
    /// Receives every validation message (default with validation on: stderr).
    std::function<void(const std::string&)> on_validation_message;
    /// Lowers the maxStorageBufferRange the builder obeys to this many bytes
    /// (0: the HBIG_VK_MAX_STORAGE_RANGE environment variable, and without it
    /// the device's own limit; a value above the device's limit is ignored).
    /// Simulates a device with a smaller limit: the builder splits its
    /// per-axis buffers at this size, so small builds exercise the split.
    std::uint64_t max_storage_buffer_range = 0;
};

/// What the chosen device is and the limits the builder obeys.
struct GpuDeviceInfo {
    std::string name;
    std::uint32_t index = 0;                ///< in the physical-device list
    std::uint32_t subgroup_size = 0;        ///< reported, never assumed
    std::uint32_t max_workgroup_invocations = 0;
    std::uint32_t max_workgroup_count_x = 0;
    std::uint32_t max_workgroup_count_y = 0;
    std::uint32_t max_shared_memory = 0;    ///< bytes per workgroup
    std::uint64_t max_storage_buffer_range = 0;  ///< the device's, or the lower cap of GpuContextOptions
    std::uint64_t max_allocation = 0;       ///< maxMemoryAllocationSize
    bool unified_memory = false;            ///< device-local memory is host-visible
    bool timestamps = false;                ///< the queue supports timestamp queries
};

/// The Vulkan instance, one device and its compute queue. Not copyable.
class GpuContext {
public:
    explicit GpuContext(const GpuContextOptions& options = {});
    ~GpuContext();
    GpuContext(const GpuContext&) = delete;
    GpuContext& operator=(const GpuContext&) = delete;

    const GpuDeviceInfo& device() const;
    /// Validation messages seen so far (always 0 without validation).
    std::size_t validation_messages() const;

    struct Impl;
    Impl& impl() { return *impl_; }

private:
    std::unique_ptr<Impl> impl_;
};

/// Which kernel writes the bitmask words (both give identical bytes).
enum class BitmaskKernel {
    /// Default: one invocation per word column sweeps the slabs, toggling
    /// each entry's bit at its first slab and one past its last.
    Sweep,
    /// The paper's kernel: 32 x 4 workgroups (32 slabs x the 4 words of a
    /// sector), ranges staged in shared memory, 32 range tests per word.
    Paper,
};

/// Options of the GPU build beyond hbig::BuildOptions.
struct GpuBuildOptions {
    BitmaskKernel bitmask = BitmaskKernel::Sweep;
    /// With the Sweep kernel: set the hierarchy bits in the sweep (atomicOr
    /// per non-zero word) instead of a separate hierarchy pass over the bitmask.
    bool hierarchy_in_sweep = true;
    /// Copies through host-visible staging buffers even on unified memory
    /// (the path discrete GPUs take; exposed so it can be tested anywhere).
    bool force_staging = false;
};

/// Times of the last GPU build, in milliseconds. The four steps come from
/// timestamp queries (0 when the queue has none); upload and readback are
/// the host copies plus any device copy; total is the wall time of build().
struct GpuTimings {
    double upload_ms = 0;     ///< entry boxes to the device
    double sort_ms = 0;       ///< centroid bounds, Morton scale and keys, radix sort
    double ranges_ms = 0;     ///< per-entry slab ranges
    double bitmask_ms = 0;    ///< bitmask words
    double hierarchy_ms = 0;  ///< hierarchy words
    double readback_ms = 0;   ///< order, bitmask and hierarchy into the Grid
    double prepare_ms = 0;    ///< host: validation, bounds, grid storage
    double submit_ms = 0;     ///< host: submit to fence signalled (device work plus driver latency)
    double device_ms = 0;     ///< first to last timestamp of the four steps
    double total_ms = 0;      ///< the whole build() call, validation and bounds included
    /// Parts each axis's bitmask and hierarchy were split into, by slabs, to
    /// stay within maxStorageBufferRange (1: no split; 0: nothing built).
    std::uint32_t axis_parts = 0;
};

/// Builds HBIGs on one GpuContext. Pipelines are created in the constructor
/// (timed apart: pipeline_ms()); buffers grow on demand and are reused.
/// One build at a time: callers that share a builder between threads lock.
class GpuBuilder {
public:
    explicit GpuBuilder(GpuContext& context);
    ~GpuBuilder();
    GpuBuilder(const GpuBuilder&) = delete;
    GpuBuilder& operator=(const GpuBuilder&) = delete;

    /// Builds into grid (its storage is reused where large enough). Same
    /// validation, options and result as Grid::build. Each axis's bitmask and
    /// hierarchy are split by slabs into as many buffers (bindings, one
    /// dispatch each) as maxStorageBufferRange and maxMemoryAllocationSize
    /// need, so any resolution the device has memory for builds; throws
    /// GpuError naming the sizes when a per-entry buffer (24 bytes per entry
    /// for the boxes) or one slab row exceeds those limits, or when the
    /// device cannot allocate a buffer.
    void build(std::span<const Box> entries, const BuildOptions& options, Grid& grid,
               const GpuBuildOptions& gpu = {});

    /// Convenience: a new grid.
    Grid build(std::span<const Box> entries, const BuildOptions& options = {},
               const GpuBuildOptions& gpu = {});

    const GpuTimings& timings() const;
    /// Wall time of creating the shader modules and pipelines and of one
    /// small warm-up build that runs each of them once (drivers finish
    /// compiling on first use), all in the constructor.
    double pipeline_ms() const;
    GpuContext& context();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace hbig

#endif  // HBIG_GPU_H

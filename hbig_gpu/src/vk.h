// vk.h - internal Vulkan helpers of hbig_gpu: result checking, RAII owners
// of device handles, and the context's state shared with the builder.
#pragma once

#include <hbig/gpu.h>

#include <vulkan/vulkan.h>

#include <atomic>
#include <string>
#include <utility>

namespace hbig::vk {

/// The name of a VkResult ("VK_ERROR_OUT_OF_DEVICE_MEMORY").
const char* result_name(VkResult r);

/// Throws hbig::Error naming the call and its result.
[[noreturn]] void fail(VkResult r, const char* call);

/// Checks every VkResult: anything but VK_SUCCESS throws.
#define HBIG_VK_CHECK(call)                                      \
    do {                                                         \
        const VkResult hbig_vk_result_ = (call);                 \
        if (hbig_vk_result_ != VK_SUCCESS) ::hbig::vk::fail(hbig_vk_result_, #call); \
    } while (0)

/// A Vulkan info struct with its sType set and every other field zero.
template <class T>
T make(VkStructureType type)
{
    T t{};
    t.sType = type;
    return t;
}

/// Owns one handle created from a VkDevice; destroyed with Destroy.
template <class T, void (*Destroy)(VkDevice, T, const VkAllocationCallbacks*)>
class Owned {
public:
    Owned() = default;
    Owned(VkDevice device, T handle) : device_(device), handle_(handle) {}
    ~Owned() { reset(); }
    Owned(Owned&& o) noexcept
        : device_(o.device_), handle_(std::exchange(o.handle_, VK_NULL_HANDLE)) {}
    Owned& operator=(Owned&& o) noexcept
    {
        if (this != &o) {
            reset();
            device_ = o.device_;
            handle_ = std::exchange(o.handle_, VK_NULL_HANDLE);
        }
        return *this;
    }
    Owned(const Owned&) = delete;
    Owned& operator=(const Owned&) = delete;

    T get() const { return handle_; }
    explicit operator bool() const { return handle_ != VK_NULL_HANDLE; }
    void reset()
    {
        if (handle_ != VK_NULL_HANDLE) Destroy(device_, handle_, nullptr);
        handle_ = VK_NULL_HANDLE;
    }

private:
    VkDevice device_ = VK_NULL_HANDLE;
    T handle_ = VK_NULL_HANDLE;
};

using Buffer = Owned<VkBuffer, vkDestroyBuffer>;
using Memory = Owned<VkDeviceMemory, vkFreeMemory>;
using ShaderModule = Owned<VkShaderModule, vkDestroyShaderModule>;
using Pipeline = Owned<VkPipeline, vkDestroyPipeline>;
using PipelineLayout = Owned<VkPipelineLayout, vkDestroyPipelineLayout>;
using DescriptorSetLayout = Owned<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout>;
using DescriptorPool = Owned<VkDescriptorPool, vkDestroyDescriptorPool>;
using CommandPool = Owned<VkCommandPool, vkDestroyCommandPool>;
using Fence = Owned<VkFence, vkDestroyFence>;
using QueryPool = Owned<VkQueryPool, vkDestroyQueryPool>;

}  // namespace hbig::vk

namespace hbig {

/// The context's Vulkan state (declared here so the builder can use it).
struct GpuContext::Impl {
    /// Owns the instance, the messenger and the device (destroyed in reverse).
    struct Instance {
        VkInstance handle = VK_NULL_HANDLE;
        VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
        VkDevice device = VK_NULL_HANDLE;
        ~Instance();
    } vk;
    VkPhysicalDevice physical = VK_NULL_HANDLE;
    VkQueue queue = VK_NULL_HANDLE;
    std::uint32_t queue_family = 0;
    std::uint32_t timestamp_bits = 0;
    float timestamp_period_ns = 1.0f;
    VkPhysicalDeviceMemoryProperties memory{};
    std::uint64_t min_storage_offset_alignment = 1;
    GpuDeviceInfo info;
    std::function<void(const std::string&)> on_message;
    std::atomic<std::size_t> messages{0};
};

}  // namespace hbig

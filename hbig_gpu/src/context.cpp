// context.cpp - the Vulkan instance (with optional validation), device
// selection by index or name, and the compute queue.
#include "vk.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <iostream>

namespace hbig {
namespace vk {

const char* result_name(VkResult r)
{
    switch (r) {
#define HBIG_VK_NAME(x) \
    case x:             \
        return #x;
        HBIG_VK_NAME(VK_SUCCESS)
        HBIG_VK_NAME(VK_NOT_READY)
        HBIG_VK_NAME(VK_TIMEOUT)
        HBIG_VK_NAME(VK_INCOMPLETE)
        HBIG_VK_NAME(VK_ERROR_OUT_OF_HOST_MEMORY)
        HBIG_VK_NAME(VK_ERROR_OUT_OF_DEVICE_MEMORY)
        HBIG_VK_NAME(VK_ERROR_INITIALIZATION_FAILED)
        HBIG_VK_NAME(VK_ERROR_DEVICE_LOST)
        HBIG_VK_NAME(VK_ERROR_MEMORY_MAP_FAILED)
        HBIG_VK_NAME(VK_ERROR_LAYER_NOT_PRESENT)
        HBIG_VK_NAME(VK_ERROR_EXTENSION_NOT_PRESENT)
        HBIG_VK_NAME(VK_ERROR_FEATURE_NOT_PRESENT)
        HBIG_VK_NAME(VK_ERROR_INCOMPATIBLE_DRIVER)
        HBIG_VK_NAME(VK_ERROR_TOO_MANY_OBJECTS)
        HBIG_VK_NAME(VK_ERROR_FORMAT_NOT_SUPPORTED)
        HBIG_VK_NAME(VK_ERROR_FRAGMENTED_POOL)
        HBIG_VK_NAME(VK_ERROR_OUT_OF_POOL_MEMORY)
        HBIG_VK_NAME(VK_ERROR_UNKNOWN)
#undef HBIG_VK_NAME
    default:
        return "VkResult (unnamed)";
    }
}

void fail(VkResult r, const char* call)
{
    const std::string what = std::string("Vulkan: ") + call + " failed with " + result_name(r) + " (" +
                             std::to_string(int(r)) + ")";
    if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY)
        throw GpuError(what + ": the device cannot hold this HBIG");
    throw GpuError(what);
}

}  // namespace vk

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

VKAPI_ATTR VkBool32 VKAPI_CALL on_debug_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                VkDebugUtilsMessageTypeFlagsEXT,
                                                const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                void* user)
{
    auto* impl = static_cast<GpuContext::Impl*>(user);
    impl->messages.fetch_add(1);
    const std::string text = std::string(severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT
                                             ? "Vulkan validation error: "
                                             : "Vulkan validation warning: ") +
                             (data && data->pMessage ? data->pMessage : "(no message)");
    if (impl->on_message)
        impl->on_message(text);
    else
        std::cerr << text << "\n";
    return VK_FALSE;
}

std::string lower(std::string s)
{
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

bool layer_available(const char* name)
{
    std::uint32_t count = 0;
    HBIG_VK_CHECK(vkEnumerateInstanceLayerProperties(&count, nullptr));
    std::vector<VkLayerProperties> layers(count);
    HBIG_VK_CHECK(vkEnumerateInstanceLayerProperties(&count, layers.data()));
    return std::any_of(layers.begin(), layers.end(),
                       [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

/// Rank for the default choice: real GPUs before virtual and CPU devices.
int preference(VkPhysicalDeviceType type)
{
    switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
        return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
        return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
        return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
        return 3;
    default:
        return 4;
    }
}

std::string device_list(const std::vector<std::string>& names)
{
    std::string s;
    for (std::size_t i = 0; i < names.size(); ++i)
        s += (i ? ", " : "") + std::to_string(i) + ": " + names[i];
    return s;
}

/// Picks a physical device by index or name part (empty: by preference).
std::uint32_t choose_device(const std::vector<VkPhysicalDevice>& devices, const std::vector<std::string>& names,
                            const std::string& selector)
{
    if (selector.empty()) {
        std::uint32_t best = 0;
        int best_rank = 1 << 30;
        for (std::uint32_t i = 0; i < devices.size(); ++i) {
            VkPhysicalDeviceProperties p;
            vkGetPhysicalDeviceProperties(devices[i], &p);
            if (preference(p.deviceType) < best_rank) {
                best_rank = preference(p.deviceType);
                best = i;
            }
        }
        return best;
    }
    const bool numeric =
        std::all_of(selector.begin(), selector.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
    if (numeric) {
        const unsigned long i = std::strtoul(selector.c_str(), nullptr, 10);
        if (selector.size() > 9 || i >= devices.size())
            throw Error("Vulkan device index " + selector + " does not exist; devices: " + device_list(names));
        return std::uint32_t(i);
    }
    for (std::uint32_t i = 0; i < names.size(); ++i)
        if (lower(names[i]).find(lower(selector)) != std::string::npos) return i;
    throw Error("no Vulkan device matches \"" + selector + "\"; devices: " + device_list(names));
}

/// HBIG_VK_MAX_STORAGE_RANGE: a byte count, with an optional K, M or G
/// suffix (powers of 1024). A malformed value is an Error naming it.
std::uint64_t parse_byte_count(const std::string& text)
{
    std::size_t digits = 0;
    while (digits < text.size() && std::isdigit(static_cast<unsigned char>(text[digits]))) ++digits;
    const std::string suffix = lower(text.substr(digits));
    const int shift = suffix.empty() ? 0 : suffix == "k" ? 10 : suffix == "m" ? 20 : suffix == "g" ? 30 : -1;
    if (digits == 0 || digits > 12 || shift < 0)
        throw Error("HBIG_VK_MAX_STORAGE_RANGE=\"" + text + "\" is not a byte count (digits, then K, M or G)");
    return std::stoull(text.substr(0, digits)) << shift;
}

bool has_extension(VkPhysicalDevice device, const char* name)
{
    std::uint32_t count = 0;
    HBIG_VK_CHECK(vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr));
    std::vector<VkExtensionProperties> ext(count);
    HBIG_VK_CHECK(vkEnumerateDeviceExtensionProperties(device, nullptr, &count, ext.data()));
    return std::any_of(ext.begin(), ext.end(),
                       [&](const VkExtensionProperties& e) { return std::strcmp(e.extensionName, name) == 0; });
}

/// The messenger of the validation layer's warnings and errors, reported to c.
VkDebugUtilsMessengerCreateInfoEXT messenger_info(GpuContext::Impl& c)
{
    auto messenger = vk::make<VkDebugUtilsMessengerCreateInfoEXT>(VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT);
    messenger.messageSeverity =
        VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messenger.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messenger.pfnUserCallback = on_debug_message;
    messenger.pUserData = &c;
    return messenger;
}

/// Creates c's instance (Vulkan 1.1), with the validation layer and its
/// messenger when asked for. No driver is GpuUnavailable; validation asked
/// for without the layer installed is a GpuError.
void create_instance(GpuContext::Impl& c, bool validation)
{
    std::vector<const char*> layers, extensions;
    if (validation) {
        if (!layer_available(kValidationLayer))
            throw GpuError(std::string("Vulkan validation requested but ") + kValidationLayer +
                        " is not installed (Debian: vulkan-validationlayers)");
        layers.push_back(kValidationLayer);
        extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    }
    auto app = vk::make<VkApplicationInfo>(VK_STRUCTURE_TYPE_APPLICATION_INFO);
    app.pApplicationName = "hbig";
    app.pEngineName = "hbig_gpu";
    app.apiVersion = VK_API_VERSION_1_1;
    const VkDebugUtilsMessengerCreateInfoEXT messenger = messenger_info(c);
    auto ici = vk::make<VkInstanceCreateInfo>(VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO);
    ici.pApplicationInfo = &app;
    ici.enabledLayerCount = std::uint32_t(layers.size());
    ici.ppEnabledLayerNames = layers.data();
    ici.enabledExtensionCount = std::uint32_t(extensions.size());
    ici.ppEnabledExtensionNames = extensions.data();
    if (validation) ici.pNext = &messenger;  // also covers instance creation
    const VkResult created = vkCreateInstance(&ici, nullptr, &c.vk.handle);
    if (created == VK_ERROR_INCOMPATIBLE_DRIVER || created == VK_ERROR_INITIALIZATION_FAILED)
        throw GpuUnavailable(std::string("no Vulkan driver (vkCreateInstance: ") + vk::result_name(created) + ")");
    HBIG_VK_CHECK(created);
    if (validation) {
        auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(c.vk.handle, "vkCreateDebugUtilsMessengerEXT"));
        if (!create) throw GpuError("Vulkan: vkCreateDebugUtilsMessengerEXT is missing");
        HBIG_VK_CHECK(create(c.vk.handle, &messenger, nullptr, &c.vk.messenger));
    }
}

/// The instance's physical devices and their names, in the driver's order.
struct PhysicalDevices {
    std::vector<VkPhysicalDevice> handles;
    std::vector<std::string> names;
};

/// Every physical device of the instance; none is GpuUnavailable.
PhysicalDevices enumerate_devices(VkInstance instance)
{
    std::uint32_t count = 0;
    HBIG_VK_CHECK(vkEnumeratePhysicalDevices(instance, &count, nullptr));
    if (count == 0) throw GpuUnavailable("no Vulkan device");
    PhysicalDevices devices;
    devices.handles.resize(count);
    HBIG_VK_CHECK(vkEnumeratePhysicalDevices(instance, &count, devices.handles.data()));
    devices.handles.resize(count);
    for (VkPhysicalDevice d : devices.handles) {
        VkPhysicalDeviceProperties p;
        vkGetPhysicalDeviceProperties(d, &p);
        devices.names.emplace_back(p.deviceName);
    }
    return devices;
}

/// The index of the device that selector names (by index or name part),
/// else the one HBIG_VK_DEVICE names, else the preferred one.
std::uint32_t select_device(const PhysicalDevices& devices, const std::string& selector)
{
    std::string chosen = selector;
    if (chosen.empty())
        if (const char* env = std::getenv("HBIG_VK_DEVICE")) chosen = env;
    return choose_device(devices.handles, devices.names, chosen);
}

/// Fills c.info, the timestamp period, the storage offset alignment and
/// the memory types from the device's limits, queried, never assumed; the
/// storage range capped by options (else HBIG_VK_MAX_STORAGE_RANGE). A
/// Vulkan 1.0 device is a GpuError.
void query_limits(GpuContext::Impl& c, const GpuContextOptions& options, const std::string& name, std::uint32_t index)
{
    auto subgroup = vk::make<VkPhysicalDeviceSubgroupProperties>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES);
    auto maint3 = vk::make<VkPhysicalDeviceMaintenance3Properties>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES);
    subgroup.pNext = &maint3;
    auto props = vk::make<VkPhysicalDeviceProperties2>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2);
    props.pNext = &subgroup;
    vkGetPhysicalDeviceProperties2(c.physical, &props);
    if (VK_API_VERSION_MAJOR(props.properties.apiVersion) == 1 && VK_API_VERSION_MINOR(props.properties.apiVersion) < 1)
        throw GpuError("Vulkan device " + name + " supports only Vulkan 1.0; hbig_gpu needs 1.1");
    const VkPhysicalDeviceLimits& lim = props.properties.limits;
    GpuDeviceInfo& info = c.info;
    info.name = name;
    info.index = index;
    info.subgroup_size = subgroup.subgroupSize;
    info.max_workgroup_invocations = lim.maxComputeWorkGroupInvocations;
    info.max_workgroup_count_x = lim.maxComputeWorkGroupCount[0];
    info.max_workgroup_count_y = lim.maxComputeWorkGroupCount[1];
    info.max_shared_memory = lim.maxComputeSharedMemorySize;
    info.max_storage_buffer_range = lim.maxStorageBufferRange;
    std::uint64_t cap = options.max_storage_buffer_range;
    if (cap == 0)
        if (const char* env = std::getenv("HBIG_VK_MAX_STORAGE_RANGE")) cap = parse_byte_count(env);
    if (cap > 0) info.max_storage_buffer_range = std::min<std::uint64_t>(info.max_storage_buffer_range, cap);
    info.max_allocation = maint3.maxMemoryAllocationSize;
    c.timestamp_period_ns = lim.timestampPeriod;
    c.min_storage_offset_alignment = lim.minStorageBufferOffsetAlignment;
    vkGetPhysicalDeviceMemoryProperties(c.physical, &c.memory);
    for (std::uint32_t i = 0; i < c.memory.memoryTypeCount; ++i) {
        const VkMemoryPropertyFlags f = c.memory.memoryTypes[i].propertyFlags;
        const VkMemoryPropertyFlags want = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT |
                                           VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                                           VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
        if ((f & want) == want) info.unified_memory = true;
    }
}

/// Picks c's queue family: the first with compute and timestamps, else the
/// first with compute (none is GpuUnavailable); sets info.timestamps.
void choose_queue_family(GpuContext::Impl& c)
{
    std::uint32_t families = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(c.physical, &families, nullptr);
    std::vector<VkQueueFamilyProperties> fam(families);
    vkGetPhysicalDeviceQueueFamilyProperties(c.physical, &families, fam.data());
    bool found = false;
    for (int pass = 0; pass < 2 && !found; ++pass)
        for (std::uint32_t i = 0; i < families && !found; ++i)
            if ((fam[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && (pass == 1 || fam[i].timestampValidBits > 0)) {
                c.queue_family = i;
                c.timestamp_bits = fam[i].timestampValidBits;
                found = true;
            }
    if (!found) throw GpuUnavailable("Vulkan device " + c.info.name + " has no compute queue");
    c.info.timestamps = c.timestamp_bits > 0 && c.timestamp_period_ns > 0;
}

/// Creates c's logical device with one queue of its family, and gets the
/// queue; no features needed.
void create_device(GpuContext::Impl& c)
{
    const float priority = 1.0f;
    auto qci = vk::make<VkDeviceQueueCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO);
    qci.queueFamilyIndex = c.queue_family;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    std::vector<const char*> device_ext;
    // Portability-subset devices must enable the extension they advertise.
    if (has_extension(c.physical, "VK_KHR_portability_subset")) device_ext.push_back("VK_KHR_portability_subset");
    auto dci = vk::make<VkDeviceCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO);
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    dci.enabledExtensionCount = std::uint32_t(device_ext.size());
    dci.ppEnabledExtensionNames = device_ext.data();
    HBIG_VK_CHECK(vkCreateDevice(c.physical, &dci, nullptr, &c.vk.device));
    vkGetDeviceQueue(c.vk.device, c.queue_family, 0, &c.queue);
}

}  // namespace

GpuContext::Impl::Instance::~Instance()
{
    if (device != VK_NULL_HANDLE) vkDestroyDevice(device, nullptr);
    if (messenger != VK_NULL_HANDLE) {
        auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(handle, "vkDestroyDebugUtilsMessengerEXT"));
        if (destroy) destroy(handle, messenger, nullptr);
    }
    if (handle != VK_NULL_HANDLE) vkDestroyInstance(handle, nullptr);
}

GpuContext::GpuContext(const GpuContextOptions& options) : impl_(std::make_unique<Impl>())
{
    Impl& c = *impl_;
    c.on_message = options.on_validation_message;
    create_instance(c, options.validation);
    const PhysicalDevices devices = enumerate_devices(c.vk.handle);
    const std::uint32_t index = select_device(devices, options.device);
    c.physical = devices.handles[index];
    query_limits(c, options, devices.names[index], index);
    choose_queue_family(c);
    create_device(c);
}

GpuContext::~GpuContext() = default;

const GpuDeviceInfo& GpuContext::device() const { return impl_->info; }
std::size_t GpuContext::validation_messages() const { return impl_->messages.load(); }
}  // namespace hbig

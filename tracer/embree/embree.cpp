#include "embree/embree.h"

#include <hbig/grid.h>

namespace hbig {

EmbreeDevice::EmbreeDevice(unsigned threads)
{
    const std::string config = threads ? "threads=" + std::to_string(threads) : std::string();
    device_ = rtcNewDevice(config.c_str());
    if (!device_) throw Error("Embree: cannot create a device (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
    rtcSetDeviceErrorFunction(device_, &EmbreeDevice::on_error, this);
    rtcSetDeviceMemoryMonitorFunction(device_, &EmbreeDevice::on_memory, this);
}

EmbreeDevice::~EmbreeDevice() { rtcReleaseDevice(device_); }

void EmbreeDevice::on_error(void* self, RTCError code, const char* message)
{
    auto* d = static_cast<EmbreeDevice*>(self);
    if (d->error_.empty())
        d->error_ = "Embree error " + std::to_string(int(code)) + ": " + (message ? message : "");
}

bool EmbreeDevice::on_memory(void* self, ssize_t bytes, bool)
{
    static_cast<EmbreeDevice*>(self)->bytes_ += bytes;
    return true;
}

void EmbreeDevice::check(const char* what) const
{
    if (error_.empty()) return;
    std::string e = std::exchange(error_, std::string());
    throw Error(std::string(what) + ": " + e);
}

}  // namespace hbig

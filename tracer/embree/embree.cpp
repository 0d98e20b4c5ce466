#include "embree/embree.h"

namespace hbig {

EmbreeDevice::EmbreeDevice(unsigned threads)
{
    const std::string config = threads ? "threads=" + std::to_string(threads) : std::string();
    device_ = rtcNewDevice(config.c_str());
    if (!device_) throw EmbreeError("Embree: cannot create a device (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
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
    throw EmbreeError(std::string(what) + ": " + e);
}

EmbreeScene make_box_scene(const EmbreeDevice& device, const Box* boxes, std::size_t n, RTCBoundsFunction bounds,
                           RTCIntersectFunctionN intersect, RTCOccludedFunctionN occluded)
{
    EmbreeScene scene(rtcNewScene(device.get()));
    EmbreeGeometry geom(rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_USER));
    rtcSetGeometryUserPrimitiveCount(geom.get(), unsigned(n));
    rtcSetGeometryUserData(geom.get(), const_cast<Box*>(boxes));
    rtcSetGeometryBoundsFunction(geom.get(), bounds, const_cast<Box*>(boxes));
    if (intersect) rtcSetGeometryIntersectFunction(geom.get(), intersect);
    if (occluded) rtcSetGeometryOccludedFunction(geom.get(), occluded);
    rtcCommitGeometry(geom.get());
    rtcAttachGeometry(scene.get(), geom.get());
    rtcCommitScene(scene.get());
    device.check("Embree: building the BVH over the boxes");
    return scene;
}

void update_box_scene(const EmbreeDevice& device, RTCScene scene, const Box* boxes, std::size_t n, RTCBoundsFunction bounds)
{
    RTCGeometry geom = rtcGetGeometry(scene, 0);
    rtcSetGeometryUserPrimitiveCount(geom, unsigned(n));
    rtcSetGeometryUserData(geom, const_cast<Box*>(boxes));
    rtcSetGeometryBoundsFunction(geom, bounds, const_cast<Box*>(boxes));
    rtcCommitGeometry(geom);
    rtcCommitScene(scene);
    device.check("Embree: rebuilding the BVH over the boxes");
}

}  // namespace hbig

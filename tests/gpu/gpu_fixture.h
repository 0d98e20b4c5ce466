// gpu_fixture.h - one validated Vulkan context and builder per test process,
// and the CPU-mirror comparison that names the first differing word, shared
// by the GPU suites.
#pragma once

#include <hbig/gpu.h>

#include "scenegen/room.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hbig::test {

/// The process-wide context (validation on) and builder; null when no device
/// exists (the reason in no_device_reason()).
GpuBuilder* shared_builder();
const std::string& no_device_reason();
/// Every validation message seen so far in this process.
const std::vector<std::string>& validation_log();

/// Base of every GPU test: fails without a device unless
/// HBIG_ALLOW_NO_VULKAN=1 (then skips, saying so), and fails any test during
/// which the validation layer said anything.
class Gpu : public ::testing::Test {
protected:
    void SetUp() override;
    void TearDown() override;
    GpuBuilder& builder() { return *builder_; }

    /// Builds on the CPU mirror and the GPU and expects identical words.
    void expect_same(const std::vector<Box>& entries, const BuildOptions& options, const GpuBuildOptions& gpu = {},
                     const std::string& what = "");

private:
    GpuBuilder* builder_ = nullptr;
    std::size_t messages_before_ = 0;
};

/// "" when the grids are word for word identical; otherwise the first
/// difference, with its axis, slab, sector and word.
std::string first_difference(const Grid& cpu, const Grid& gpu);

}  // namespace hbig::test

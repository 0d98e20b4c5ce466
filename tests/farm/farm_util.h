// Helpers of the farm suites: an animated scene, every channel of an EXR,
// and the one-node Slurm cluster the farm tests run on.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace hbig::test {

/// The Cornell box animated by `hbig scene animate` (its light drifts, the
/// camera dollies), written into dir; its path.
std::filesystem::path animated_cornell(const std::filesystem::path& dir);

/// The shipped atrium with 256 scattered lights, animated as `hbig scene
/// animate` animates it (drifting lights, sweeping spots, a camera move):
/// the project's animated scene, small enough for tests. Its path.
std::filesystem::path animated_atrium(const std::filesystem::path& dir);

/// Every channel's name and every value of an EXR (the data window), and
/// its display window: what two renders of the same image share bit for bit.
struct Channels {
    int width = 0, height = 0, x = 0, y = 0, full_width = 0, full_height = 0;
    std::vector<std::string> names;
    std::vector<float> values;
    bool operator==(const Channels&) const = default;
};
Channels channels(const std::filesystem::path& exr);

/// True when Slurm answers (tools/slurm_local.sh start exports SLURM_CONF).
/// Farm tests skip without one, and fail where HBIG_REQUIRE_SLURM is set
/// (CI's farm step, which starts the cluster).
bool slurm_available(std::string* why);

/// Runs a shell command line; its exit status, stdout in *out.
int run_shell(const std::string& command, std::string* out = nullptr);

}  // namespace hbig::test

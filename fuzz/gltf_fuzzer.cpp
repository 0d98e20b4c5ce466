// fuzz_gltf / fuzz_glb: any bytes as a .gltf or .glb file through the whole
// loader (container, schema, validation, conversion, animations and their
// poses) and the lookup entries made from what it accepts. Refusal (hbig::Error) is the expected outcome
// for most inputs; a crash, a sanitizer report, any other exception, a hang
// or unbounded memory is a finding.
#include "fuzz_file.h"

#include "scene/gltf_animation.h"
#include "scene/gltf_loader.h"
#include "lights/light.h"

#include <hbig/error.h>

#include <cmath>
#include <cstdlib>

namespace {

/// What the loader admits must be safe to use: every light's box finite,
/// every vertex within the admitted coordinates.
void check(const hbig::Scene& scene)
{
    for (const hbig::PunctualLight& l : scene.lights) {
        const hbig::Box b = hbig::light_box(l, hbig::light_radius(l, hbig::kDefaultLightCutoff));
        for (int a = 0; a < 3; ++a)
            if (!std::isfinite(b.lo[a]) || !std::isfinite(b.hi[a])) std::abort();
    }
    for (const hbig::TriangleMesh& m : scene.meshes)
        for (const glm::vec3& v : m.positions)
            if (!hbig::admissible(v)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const std::filesystem::path file = hbig::fuzz::write_input(data, size, HBIG_FUZZ_EXTENSION);
    try {
        const hbig::GltfScene gltf(file);
        check(gltf.scene());
        // Animations: the poses at the start, between keys and past the end
        // (a pose the file cannot hold is refused, as a file is).
        if (!gltf.animations().empty()) {
            const auto [start, end] = gltf.animations().range({});
            for (const double t : {start, 0.5 * (start + end) + 1e-3, end + 1.0}) check(gltf.scene_at(t));
        }
    } catch (const hbig::Error&) {
    }
    return 0;
}

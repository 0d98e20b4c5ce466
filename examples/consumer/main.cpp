// Builds an HBIG over three light volumes and asks which may touch a point.
#include <hbig/grid.h>

#include <cstdio>
#include <vector>

int main()
{
    const std::vector<hbig::Box> lights{
        {{0, 0, 0}, {2, 2, 2}},
        {{1, 1, 1}, {3, 3, 3}},
        {{5, 5, 5}, {6, 6, 6}},
    };
    hbig::BuildOptions options;
    options.resolution = 64;
    const hbig::Grid grid = hbig::Grid::build(lights, options);

    int found = 0;
    grid.for_each_candidate({1.5f, 1.5f, 1.5f}, [&](std::uint32_t light) {
        if (lights[light].contains({1.5f, 1.5f, 1.5f})) {
            std::printf("light %u\n", light);
            ++found;
        }
    });
    std::printf("%d lights in range, grid holds %zu bytes\n", found, grid.memory_bytes());
    return found == 2 ? 0 : 1;
}

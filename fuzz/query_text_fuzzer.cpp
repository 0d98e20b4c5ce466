// fuzz_query_text: any bytes as an `hbig query` boxes file and points file.
#include "fuzz_file.h"

#include "text_input.h"

#include <hbig/error.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const std::filesystem::path file = hbig::fuzz::write_input(data, size, ".txt");
    try {
        hbig::read_boxes(file);
    } catch (const hbig::Error&) {
    }
    try {
        hbig::read_points(file);
    } catch (const hbig::Error&) {
    }
    return 0;
}

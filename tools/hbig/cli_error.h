// cli_error.h - the exit statuses of the hbig program (DESIGN.md §9).
#pragma once

#include <stdexcept>
#include <string>

namespace hbig {

/// Malformed input, file or option: exit status 2.
struct InputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// Any other failure (e.g. an unwritable output): exit status 1.
struct RunError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

inline constexpr int kExitInput = 2;
inline constexpr int kExitFailure = 1;

}  // namespace hbig

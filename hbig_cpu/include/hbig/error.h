// hbig/error.h - the one exception hierarchy of the project (DESIGN.md §9).
//
// Every exception hbig throws is an Error. An Error itself is the caller's
// fault: a malformed file, option, entry or size (the hbig program exits 2).
// A RunError is a failure with valid input: an unwritable output, Embree,
// the GPU (exit 1). Subclasses only name where the failure came from; the
// exit status is decided once, by exit_status().
#ifndef HBIG_ERROR_H
#define HBIG_ERROR_H

#include <stdexcept>

namespace hbig {

inline constexpr int kExitInput = 2;    ///< malformed input, file or option
inline constexpr int kExitFailure = 1;  ///< any other failure

/// Bad input: invalid entries, options or sizes (exit status 2).
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
    /// The hbig program's exit status for this error.
    virtual int exit_status() const noexcept { return kExitInput; }
};

/// Valid input, but the run failed (exit status 1).
class RunError : public Error {
public:
    using Error::Error;
    int exit_status() const noexcept override { return kExitFailure; }
};

/// The exit status for any exception: an Error's own, else a failure.
inline int exit_status(const std::exception& e) noexcept
{
    const auto* error = dynamic_cast<const Error*>(&e);
    return error ? error->exit_status() : kExitFailure;
}

}  // namespace hbig

#endif  // HBIG_ERROR_H

// util/atomic_file.h - an output file is written whole or not at all
// (DESIGN.md §9): the writer fills a temporary file beside the target, which
// is renamed onto the target on commit() and removed otherwise. The one
// writer of every file the project makes (images, scenes, tables, JSON).
#pragma once

#include <filesystem>
#include <hbig/error.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace hbig {

/// An output that cannot be written (exit status 1, not a bad-input error).
class OutputError : public RunError {
public:
    using RunError::RunError;
};

class AtomicOutput {
public:
    /// Creates the temporary file now, so an unwritable target fails before
    /// any work; its name keeps target's extension (writers that pick the
    /// format by extension still work). Throws OutputError naming target.
    explicit AtomicOutput(std::filesystem::path target);
    ~AtomicOutput();
    AtomicOutput(const AtomicOutput&) = delete;
    AtomicOutput& operator=(const AtomicOutput&) = delete;

    /// The temporary file to write.
    const std::string& temp_path() const { return temp_; }
    const std::filesystem::path& target() const { return target_; }
    /// Writes data into the temporary file (replacing what was there).
    void write(std::string_view data);
    /// Renames the temporary file onto the target; throws OutputError.
    void commit();

private:
    std::filesystem::path target_;
    std::string temp_;
    bool committed_ = false;
};

/// Writes data to path whole or not at all (an AtomicOutput written and
/// committed); throws OutputError naming the file.
void write_file_atomically(const std::filesystem::path& path, std::string_view data);

}  // namespace hbig

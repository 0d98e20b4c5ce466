// util/atomic_file.h - an output file is written whole or not at all
// (DESIGN.md §9). The writer fills a temporary file; commit() flushes it to
// disk (fsync) and renames it onto the target, or, for a target that is not
// a regular file (a device such as /dev/null, a pipe, `-` for standard
// output), copies it there, never replacing the node. Any failure leaves the
// old target intact and removes the temporary file, as does SIGINT, SIGTERM,
// SIGHUP or a crash signal while it exists. The one writer of every file the
// project makes (images, scenes, tables, JSON).
#pragma once

#include <filesystem>
#include <hbig/error.h>

#include <cstdint>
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
    /// any work: beside the target (its symlink resolved), or in the
    /// temporary folder for a non-regular target. Its name keeps target's
    /// extension. Throws OutputError naming target.
    explicit AtomicOutput(std::filesystem::path target);
    ~AtomicOutput();
    AtomicOutput(const AtomicOutput&) = delete;
    AtomicOutput& operator=(const AtomicOutput&) = delete;

    /// The temporary file to write.
    const std::string& temp_path() const { return temp_; }
    const std::filesystem::path& target() const { return target_; }
    /// True for `-` and for a target that is a character device, a pipe or a
    /// socket (a block device is refused).
    bool direct() const { return direct_; }
    /// Writes data into the temporary file (replacing what was there).
    void write(std::string_view data);
    /// Syncs the temporary file and renames it onto the target (or copies it
    /// to a non-regular target); throws OutputError, the target unchanged,
    /// when the sync fails or, after write(), the file on disk is not the
    /// size written. A writer that fills temp_path() itself checks its own
    /// file (util/image_io.h's writes read it back).
    void commit();

private:
    void copy_to_target();

    std::filesystem::path target_, final_;  ///< as given; the file renamed onto (symlink resolved)
    std::string temp_;
    std::int64_t written_ = -1;  ///< bytes the last write() put in the temporary file; -1: none
    bool direct_ = false, committed_ = false;
    int slot_ = -1;  ///< in the signal-cleanup table
};

/// Writes data to path whole or not at all (an AtomicOutput written and
/// committed); throws OutputError naming the file.
void write_file_atomically(const std::filesystem::path& path, std::string_view data);

}  // namespace hbig

#include "util/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <mutex>
#include <sys/stat.h>
#include <unistd.h>

namespace hbig {
namespace {

[[noreturn]] void fail(const std::filesystem::path& target, int error)
{
    throw OutputError(target.string() + ": cannot write (" + std::strerror(error) + ")");
}

// --- removing temporary files on a signal -------------------------------
//
// A fixed table the handler can read without locks or allocation: a slot is
// published (used = true) only after its path is written.

constexpr int kSlots = 32;
struct Slot {
    std::atomic<bool> used{false};
    char path[PATH_MAX] = {};
};
Slot g_slots[kSlots];

constexpr int kCleanupSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL};

extern "C" void remove_temporaries_and_die(int sig)
{
    for (Slot& s : g_slots)
        if (s.used.load(std::memory_order_acquire)) ::unlink(s.path);  // async-signal-safe
    std::signal(sig, SIG_DFL);
    ::raise(sig);
}

/// Installs the handler once, on signals whose disposition is the default
/// (a shell's ignored SIGHUP stays ignored, a sanitizer's handler stays).
/// Ignores SIGXFSZ so that a file-size limit fails the write (EFBIG) instead
/// of killing the process before it can clean up.
void install_cleanup()
{
    static std::once_flag once;
    std::call_once(once, [] {
        for (int sig : kCleanupSignals) {
            struct sigaction old {};
            if (::sigaction(sig, nullptr, &old) != 0 || (old.sa_flags & SA_SIGINFO) || old.sa_handler != SIG_DFL) continue;
            struct sigaction sa {};
            sa.sa_handler = remove_temporaries_and_die;
            sigemptyset(&sa.sa_mask);
            ::sigaction(sig, &sa, nullptr);
        }
        std::signal(SIGXFSZ, SIG_IGN);
    });
}

int register_temporary(const std::string& path)
{
    if (path.size() >= PATH_MAX) return -1;
    static std::mutex claim;  // between threads; the handler only reads published slots
    std::lock_guard<std::mutex> lock(claim);
    for (int i = 0; i < kSlots; ++i)
        if (!g_slots[i].used.load(std::memory_order_relaxed)) {
            std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
            g_slots[i].used.store(true, std::memory_order_release);
            return i;
        }
    return -1;  // more live outputs than slots: still atomic, not removed on a signal
}

void unregister_temporary(int slot)
{
    if (slot >= 0) g_slots[slot].used.store(false, std::memory_order_release);
}

bool is_stdout(const std::filesystem::path& p) { return p == "-"; }

/// Writes all of data to fd; false with errno set on failure.
bool write_all(int fd, const char* data, std::size_t size)
{
    std::size_t done = 0;
    while (done < size) {
        const ssize_t w = ::write(fd, data + done, size - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            if (w == 0) errno = EIO;
            return false;
        }
        done += std::size_t(w);
    }
    return true;
}

}  // namespace

AtomicOutput::AtomicOutput(std::filesystem::path target) : target_(std::move(target)), final_(target_)
{
    install_cleanup();
    struct stat st {};
    const bool exists = ::stat(target_.c_str(), &st) == 0;
    if (exists && S_ISBLK(st.st_mode)) throw OutputError(target_.string() + ": cannot write (a block device; refused)");
    direct_ = is_stdout(target_) || (exists && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode)));
    std::error_code ec;
    if (!direct_ && std::filesystem::is_symlink(target_, ec)) {
        // Replace the file the link points at, not the link.
        const std::filesystem::path resolved = std::filesystem::weakly_canonical(target_, ec);
        if (!ec) final_ = resolved;
    }
    std::filesystem::path dir = final_.has_parent_path() ? final_.parent_path() : ".";
    if (direct_) {
        dir = std::filesystem::temp_directory_path(ec);
        if (ec) dir = "/tmp";
    }
    const std::string ext = is_stdout(target_) ? std::string() : final_.extension().string();
    std::string name(1, '.');
    name += is_stdout(target_) ? std::string("stdout") : final_.stem().string();
    name += ".tmp.XXXXXX";
    name += ext;
    temp_ = (dir / name).string();
    const int fd = ::mkstemps(temp_.data(), int(ext.size()));
    if (fd < 0) fail(target_, errno);
    slot_ = register_temporary(temp_);
    ::fchmod(fd, 0644);
    ::close(fd);
}

AtomicOutput::~AtomicOutput()
{
    if (!committed_) ::unlink(temp_.c_str());
    unregister_temporary(slot_);
}

void AtomicOutput::write(std::string_view data)
{
    const int fd = ::open(temp_.c_str(), O_WRONLY | O_TRUNC);
    if (fd < 0) fail(target_, errno);
    if (!write_all(fd, data.data(), data.size())) {
        const int e = errno;
        ::close(fd);
        fail(target_, e);
    }
    if (::close(fd) != 0) fail(target_, errno);
    written_ = std::int64_t(data.size());
}

void AtomicOutput::copy_to_target()
{
    const int in = ::open(temp_.c_str(), O_RDONLY);
    if (in < 0) fail(target_, errno);
    const int out = is_stdout(target_) ? STDOUT_FILENO : ::open(target_.c_str(), O_WRONLY);
    if (out < 0) {
        const int e = errno;
        ::close(in);
        fail(target_, e);
    }
    char buf[1 << 16];
    int error = 0;
    for (;;) {
        const ssize_t n = ::read(in, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) error = errno;
        if (n <= 0) break;
        if (!write_all(out, buf, std::size_t(n))) {
            error = errno;
            break;
        }
    }
    ::close(in);
    if (out != STDOUT_FILENO && ::close(out) != 0 && !error) error = errno;
    if (error) fail(target_, error);
}

void AtomicOutput::commit()
{
    // The data reaches the disk before the name does: a crash after the
    // rename never shows a truncated file under the target's name.
    const int fd = ::open(temp_.c_str(), O_RDONLY);
    if (fd < 0) fail(target_, errno);
    struct stat st {};
    const bool synced = ::fsync(fd) == 0 || errno == EINVAL;  // EINVAL: a file system without fsync
    const int e = errno;
    const bool stated = ::fstat(fd, &st) == 0;
    ::close(fd);
    if (!synced) fail(target_, e);
    if (!stated) fail(target_, EIO);
    if (written_ >= 0 && std::int64_t(st.st_size) != written_)
        throw OutputError(target_.string() + ": cannot write (the file on disk holds " + std::to_string(st.st_size) + " of the " +
                          std::to_string(written_) + " bytes written)");
    if (direct_) {
        copy_to_target();
        ::unlink(temp_.c_str());
        committed_ = true;
        return;
    }
    if (std::rename(temp_.c_str(), final_.c_str()) != 0) fail(target_, errno);
    committed_ = true;
    const std::filesystem::path dir = final_.has_parent_path() ? final_.parent_path() : ".";
    if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY); dfd >= 0) {  // the rename itself, best effort
        ::fsync(dfd);
        ::close(dfd);
    }
}

void write_file_atomically(const std::filesystem::path& path, std::string_view data)
{
    AtomicOutput out(path);
    out.write(data);
    out.commit();
}

}  // namespace hbig

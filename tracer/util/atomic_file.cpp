#include "util/atomic_file.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace hbig {
namespace {

[[noreturn]] void fail(const std::filesystem::path& target, int error)
{
    throw OutputError(target.string() + ": cannot write (" + std::strerror(error) + ")");
}

}  // namespace

AtomicOutput::AtomicOutput(std::filesystem::path target) : target_(std::move(target))
{
    const std::filesystem::path dir = target_.has_parent_path() ? target_.parent_path() : ".";
    const std::string ext = target_.extension().string();
    std::string name(1, '.');
    name += target_.stem().string();
    name += ".tmp.XXXXXX";
    name += ext;
    temp_ = (dir / name).string();
    const int fd = mkstemps(temp_.data(), int(ext.size()));
    if (fd < 0) fail(target_, errno);
    ::fchmod(fd, 0644);
    ::close(fd);
}

AtomicOutput::~AtomicOutput()
{
    if (!committed_) std::remove(temp_.c_str());
}

void AtomicOutput::write(std::string_view data)
{
    const int fd = ::open(temp_.c_str(), O_WRONLY | O_TRUNC);
    if (fd < 0) fail(target_, errno);
    std::size_t done = 0;
    while (done < data.size()) {
        const ssize_t w = ::write(fd, data.data() + done, data.size() - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            const int e = errno;
            ::close(fd);
            fail(target_, e);
        }
        done += std::size_t(w);
    }
    if (::close(fd) != 0) fail(target_, errno);
}

void AtomicOutput::commit()
{
    if (std::rename(temp_.c_str(), target_.c_str()) != 0) fail(target_, errno);
    committed_ = true;
}

void write_file_atomically(const std::filesystem::path& path, std::string_view data)
{
    AtomicOutput out(path);
    out.write(data);
    out.commit();
}

}  // namespace hbig

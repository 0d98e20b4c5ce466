#include "atomic_file.h"

#include <hbig/error.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace hbig {

void write_file_atomically(const std::filesystem::path& path, std::string_view data)
{
    const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
    std::string name(1, '.');  // built piecewise: GCC 12 warns falsely (-Wrestrict) on "." + s
    name += path.filename().string();
    name += ".XXXXXX";
    std::string tmp = (dir / name).string();
    const int fd = mkstemp(tmp.data());
    if (fd < 0) throw RunError(path.string() + ": cannot write (" + std::strerror(errno) + ")");
    std::size_t done = 0;
    bool ok = true;
    while (ok && done < data.size()) {
        const ssize_t w = ::write(fd, data.data() + done, data.size() - done);
        if (w < 0 && errno == EINTR) continue;
        ok = w > 0;
        if (ok) done += std::size_t(w);
    }
    const int saved = errno;
    ok = ::fchmod(fd, 0644) == 0 && ok;
    ok = ::close(fd) == 0 && ok;
    if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int e = ok ? errno : saved;
        std::remove(tmp.c_str());
        throw RunError(path.string() + ": cannot write (" + std::strerror(e) + ")");
    }
}

}  // namespace hbig

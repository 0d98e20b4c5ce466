#include "util/image_io.h"

#include <hbig/error.h>

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <vector>
#include <mutex>

namespace hbig {
namespace {

constexpr const char* kPluginFile = "libhbig_oiio.so";
constexpr const char* kPluginVariable = "HBIG_OIIO_PLUGIN";

/// The plugin, loaded once: its table, or why it could not be loaded.
struct Loaded {
    const ImageIoPlugin* api = nullptr;
    std::string path, error;
};

/// Where the program's own search path (its run path, then
/// LD_LIBRARY_PATH and the system's folders) holds the plugin; empty when
/// none does. Searched here rather than by dlopen of the bare name: dlopen
/// searches its caller's run path, and under AddressSanitizer the caller is
/// the sanitizer's interceptor, not the program.
std::string find_on_search_path()
{
    void* self = dlopen(nullptr, RTLD_NOW);
    if (!self) return {};
    Dl_serinfo size{};
    std::string found;
    if (dlinfo(self, RTLD_DI_SERINFOSIZE, &size) == 0 && size.dls_size >= sizeof(Dl_serinfo)) {
        std::vector<unsigned char> buffer(size.dls_size);
        auto* info = reinterpret_cast<Dl_serinfo*>(buffer.data());
        *info = size;  // dls_size and dls_cnt, as RTLD_DI_SERINFO expects them
        if (dlinfo(self, RTLD_DI_SERINFO, info) == 0) {
            for (unsigned i = 0; i < info->dls_cnt && found.empty(); ++i) {
                const std::filesystem::path candidate = std::filesystem::path(info->dls_serpath[i].dls_name) / kPluginFile;
                std::error_code ec;
                if (std::filesystem::is_regular_file(candidate, ec)) found = candidate.string();
            }
        }
    }
    dlclose(self);
    return found;
}

Loaded load_plugin()
{
    Loaded l;
    const char* named = std::getenv(kPluginVariable);
    const bool by_variable = named && *named;
    std::string file = by_variable ? std::string(named) : find_on_search_path();
    if (file.empty()) file = kPluginFile;  // dlopen's own search, for the message if nothing else
    dlerror();
    // Local: its symbols (and OpenImageIO's) stay out of the program's namespace.
    void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        const char* why = dlerror();
        l.error = "cannot load the OpenImageIO plugin " + file + (by_variable ? std::string(" ($") + kPluginVariable + ")" : "") +
                  ": " + (why ? why : "unknown reason") + " (set " + kPluginVariable + " to its path)";
        return l;
    }
    using Entry = const ImageIoPlugin* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(handle, "hbig_image_io_plugin"));
    const ImageIoPlugin* api = entry ? entry() : nullptr;
    if (!api || api->abi != kImageIoAbi) {
        l.error = file + ": not this build's OpenImageIO plugin (" +
                  (api ? "interface " + std::to_string(api->abi) + ", expected " + std::to_string(kImageIoAbi) : std::string("no entry point")) +
                  ")";
        return l;  // left loaded: unloading a library that ran its constructors is not worth the risk
    }
    l.api = api;
    char where[4096];
    if (dlinfo(handle, RTLD_DI_ORIGIN, where) == 0)
        l.path = std::string(where) + "/" + kPluginFile;
    else
        l.path = file;
    return l;
}

const Loaded& loaded()
{
    static std::once_flag once;
    static Loaded l;
    std::call_once(once, [] { l = load_plugin(); });
    return l;
}

const ImageIoPlugin& plugin()
{
    const Loaded& l = loaded();
    if (!l.api) throw Error(l.error);
    return *l.api;
}

}  // namespace

std::string write_image(const ImageWrite& image) { return plugin().write(image); }

std::string read_image(const std::string& path, const std::function<int(const ImageInfo&)>& channels_to_read, ImageRead& out)
{
    return plugin().read(path, channels_to_read, out);
}

std::string image_io_plugin_path()
{
    plugin();
    return loaded().path;
}

}  // namespace hbig

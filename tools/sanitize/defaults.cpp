// Default sanitizer options, compiled into every executable of an
// HBIG_SANITIZE build (the hbig program and the test suites), so that a run by
// hand, by CTest, or as the child `hbig` of a CLI or bad-input test reports the
// same way. Any AddressSanitizer, UBSan or LeakSanitizer finding ends the
// process with exit status 99, which no test accepts (hbig itself exits 0, 1
// or 2; a test that expects 2 for bad input must not mistake a sanitizer
// report for it). ASAN_OPTIONS, UBSAN_OPTIONS and LSAN_OPTIONS in the
// environment still override these.

#ifndef HBIG_LSAN_SUPPRESSIONS
#error "HBIG_LSAN_SUPPRESSIONS (the path of tools/sanitize/lsan.supp) must be defined"
#endif

#include <dlfcn.h>
#include <link.h>

#include <cstring>

namespace {

// The one shared library a sanitized process keeps loaded when it is closed:
// lavapipe, Mesa's CPU Vulkan driver. Mesa 22.3.6-1+deb12u2 (Debian 12's
// current mesa-vulkan-drivers) leaves a 128-byte block allocated at
// vkDestroyInstance whose only pointer lives in the driver's own data. The
// Vulkan loader unloads the driver there, the pointer is unmapped with it, and
// at exit LeakSanitizer reports a "direct leak" in "<unknown module>" (exit
// 99). That block is not a leak of hbig's, and a suppression cannot name it
// (its stack has no module or function left to match), while suppressing
// "<unknown module>" would hide any leak whose stack passes through an unloaded
// library. Keeping the driver mapped until exit, as a process that never
// destroys its instance does, leaves that block reachable from the driver's
// data; every other library is closed as usual, and every other leak, of hbig
// or of the driver, is still reported (tests/sanitize checks both).
constexpr const char* kKeptLoaded = "libvulkan_lvp.so";

bool keep_loaded(void* handle)
{
    link_map* map = nullptr;
    if (handle == nullptr || dlinfo(handle, RTLD_DI_LINKMAP, &map) != 0 || map == nullptr || map->l_name == nullptr)
        return false;
    const char* slash = std::strrchr(map->l_name, '/');
    return std::strcmp(slash ? slash + 1 : map->l_name, kKeptLoaded) == 0;
}

}  // namespace

extern "C" {

// Interposes the C library's dlclose (the executable's definition comes first
// in the symbol search; the next one is the sanitizer runtime's interceptor,
// then the C library's): a close of the driver above is a no-op, every other
// close goes on unchanged.
__attribute__((visibility("default"), used)) int dlclose(void* handle) noexcept
{
    using Dlclose = int (*)(void*);
    static const auto next = reinterpret_cast<Dlclose>(dlsym(RTLD_NEXT, "dlclose"));
    if (keep_loaded(handle)) return 0;
    return next(handle);
}

__attribute__((visibility("default"), used)) const char* __asan_default_options()
{
    // intercept_tls_get_addr=0: GCC 12's LeakSanitizer misreads glibc 2.36's
    // dynamic TLS blocks (those of libraries loaded with dlopen: the
    // OpenImageIO plugin's, util/image_io.h) and its tracer dies of SIGSEGV
    // at exit (exit 99, "LeakSanitizer has encountered a fatal error"). Not
    // intercepting __tls_get_addr leaves dynamic TLS unscanned; static TLS,
    // stacks and globals are scanned as before.
    return "exitcode=99:halt_on_error=1:abort_on_error=0:detect_leaks=1:check_initialization_order=1:intercept_tls_get_addr=0";
}

__attribute__((visibility("default"), used)) const char* __ubsan_default_options()
{
    return "exitcode=99:halt_on_error=1:print_stacktrace=1";
}

__attribute__((visibility("default"), used)) const char* __lsan_default_options()
{
    return "exitcode=99:suppressions=" HBIG_LSAN_SUPPRESSIONS;
}

}  // extern "C"

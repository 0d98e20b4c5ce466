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

extern "C" {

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

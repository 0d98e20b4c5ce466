// run_hbig.h - runs the hbig program as a user would and captures its
// standard output, standard error and exit status.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace hbig::test {

struct RunResult {
    int status = -1;  ///< exit status, or -1 when killed by a signal
    std::string out, err;
};

/// A fresh folder under the build tree for one test's files.
inline std::filesystem::path scratch_dir(const std::string& name)
{
    const std::filesystem::path dir = std::filesystem::path(HBIG_TEST_TMP) / (name + "." + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

inline std::string slurp(const std::filesystem::path& p)
{
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text)
{
    std::ofstream(p, std::ios::binary) << text;
}

/// Runs `hbig ARGS` (ARGS as shell words) with output captured in dir.
inline RunResult run_hbig(const std::string& args, const std::filesystem::path& dir)
{
    const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    const std::string cmd = std::string("'") + HBIG_EXE + "' " + args + " > '" + out.string() + "' 2> '" + err.string() +
                            "' < /dev/null";
    const int raw = std::system(cmd.c_str());
    RunResult r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
}

}  // namespace hbig::test

// commands.h - the subcommands of the `hbig` program, one file each.
#pragma once

#include <CLI/CLI.hpp>

namespace hbig {

/// Each adds its subcommand to app; when chosen, its callback stores the
/// exit status in status (errors are thrown as Error / RunError).
void add_query_command(CLI::App& app, int& status);
/// `bench` and every study in its table (bench/bench.cpp).
void add_bench_command(CLI::App& app, int& status);
void add_render_command(CLI::App& app, int& status);
void add_scene_command(CLI::App& app, int& status);

}  // namespace hbig

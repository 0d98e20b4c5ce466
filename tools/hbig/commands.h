// commands.h - the subcommands of the `hbig` program, one file each.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace hbig {

/// Each adds its subcommand to app; when chosen, its callback stores the
/// exit status in status (errors are thrown as Error / RunError).
void add_query_command(CLI::App& app, int& status);
/// `bench` and every study in its table (bench/bench.cpp).
void add_bench_command(CLI::App& app, int& status);
/// check_only: the callback checks the options (render_cmd.cpp
/// check_render) and renders nothing.
void add_render_command(CLI::App& app, int& status, bool check_only = false);
/// Throws Error (exit 2) when `hbig render ARGS` would refuse its options,
/// frames or output pattern before loading the scene.
void check_render_arguments(const std::vector<std::string>& args);
/// `hbig assemble` and `hbig farm` (farm_cmd.cpp).
void add_assemble_command(CLI::App& app, int& status);
void add_farm_command(CLI::App& app, int& status);
void add_scene_command(CLI::App& app, int& status);

}  // namespace hbig

// commands.h - the subcommands of the `hbig` program, one file each.
#pragma once

#include <CLI/CLI.hpp>

namespace hbig {

/// Each adds its subcommand to app; when chosen, its callback stores the
/// exit status in status (errors are thrown as Error / RunError).
void add_query_command(CLI::App& app, int& status);
void add_bench_command(CLI::App& app, int& status);
/// Adds `bench gpu` under the `bench` subcommand (call after add_bench_command).
void add_bench_gpu_command(CLI::App& app, int& status);
/// Adds `bench build` under the `bench` subcommand (call after add_bench_command).
void add_bench_build_command(CLI::App& app, int& status);
/// Adds `bench stress` under the `bench` subcommand.
void add_bench_stress_command(CLI::App& app, int& status);
/// Adds `bench lights|decals|ablation|error` (rendering studies) under `bench`.
void add_bench_studies_commands(CLI::App& app, int& status);
void add_render_command(CLI::App& app, int& status);
void add_scene_command(CLI::App& app, int& status);

}  // namespace hbig

// hbig/option_checks.h - one numeric admission rule for every command's
// options (DESIGN.md §9): an integer option takes a decimal that fits its
// type (no sign for unsigned ones, no wrap-around), a float option a finite
// number within float range (no nan, inf or 1e39). Applied to the whole
// command tree once, before parsing, so no command can forget it.
#pragma once

#include <CLI/CLI.hpp>

namespace hbig {

/// Adds the checks to every integer and floating-point option of app and
/// of all its subcommands, however deep.
void add_number_checks(CLI::App& app);

}  // namespace hbig

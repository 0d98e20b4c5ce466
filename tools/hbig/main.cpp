// hbig - the command-line program: render, scene, query, bench (DESIGN.md §8).
#include <hbig/error.h>
#include "commands.h"
#include "option_checks.h"

#include "lookup/registry.h"

#include <hbig/gpu.h>
#include <hbig/grid.h>

#include <iostream>
#include <new>

int main(int argc, char** argv)
{
    CLI::App app{"hbig: many-light, many-decal path tracing with Hierarchical Bitmask Implicit Grids"};
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string("hbig ") + HBIG_VERSION);
    app.footer(hbig::strategy_table_text());
    int status = 0;
    hbig::add_query_command(app, status);
    hbig::add_bench_command(app, status);
    hbig::add_render_command(app, status);
    hbig::add_scene_command(app, status);
    hbig::add_assemble_command(app, status);
    hbig::add_farm_command(app, status);
    hbig::add_number_checks(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "hbig: " << e.what() << " (see hbig --help)\n";
        return hbig::kExitInput;
    } catch (const std::bad_alloc&) {
        std::cerr << "hbig: out of memory (an allocation this machine could not give; try a smaller --res, resolution or scene)\n";
        return hbig::kExitFailure;
    } catch (const std::exception& e) {  // the exit status is decided here only (hbig/error.h)
        std::cerr << "hbig: " << e.what() << "\n";
        return hbig::exit_status(e);
    }
    return status;
}

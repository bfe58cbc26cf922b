// Entry point of the grain command: parses the subcommand, runs it, maps failures to exit codes.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <string>

#include "command.hpp"
#include "grain/core/allocator.hpp"

int main(int argc, char** argv) {
  using namespace grain::tools;
  grain::set_up_process_allocator(argv);
  CLI::App app{"grain: puts grain (leather-like micro-relief) onto die surface meshes by 3D image quilting"};
  app.require_subcommand(1);
  // The version says whether the build checks its invariants, so a benchmark figure shows what it measured.
  app.set_version_flag("--version", std::string("grain ") + GRAIN_VERSION +
                                        (grain::asserts_enabled() ? " (asserts on)" : " (asserts off)"));
  Action action;
  register_gen(app, action);
  register_inspect(app, action);
  register_ingest(app, action);
  register_export(app, action);
  register_normals(app, action);
  register_label(app, action);
  register_plan(app, action);
  register_elements(app, action);
  register_mask(app, action);
  register_apply(app, action);
  register_merge(app, action);
  register_run(app, action);
  register_slurm(app, action);
  register_synth(app, action);
  register_quilt_elements(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message (or the help) and has its own codes; README promises 2 for any bad command line.
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  install_stop_handlers();
  try {
    return action ? action() : kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "grain: internal error: %s\n", e.what());
    return kExitFailure;
  } catch (...) {
    std::fprintf(stderr, "grain: internal error: unknown exception\n");
    return kExitFailure;
  }
}

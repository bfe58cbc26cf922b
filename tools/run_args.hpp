// The options of `grain run`, which `grain slurm` takes as well: its jobs are `grain run` with the same options and
// --stage (run_command.cpp holds the parsing and the job).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "grain/streaming/normals.hpp"
#include "preview_output.hpp"
#include "stage_options.hpp"

namespace grain::tools {

struct RunArgs {
  std::string input, output, work, report, memory = "1G";
  std::string stage, tiles;  ///< --stage: only that stage of the job; --tiles: apply's share
  IngestArgs ingest;
  std::uint32_t smoothing_passes = streaming::kDefaultSmoothingPasses;
  PlanArgs plan;
  ApplyArgs apply;
  std::vector<std::string> attributes;
  PreviewArgs preview;
  bool keep_work = false, check = false, quiet = false;
  int threads = 0;
};

/// Every option of `grain run` on `cmd`, --stage and --tiles included.
void add_run_options(CLI::App* cmd, RunArgs& args);
/// What `grain run` refuses before any work: the output's format and folder, PLY attributes, the preview's view,
/// --memory, the apply and plan options. Errors: InvalidArgument or Io naming the option or file.
Status check_run_args(const RunArgs& args);
/// The work folder: --work, or OUTPUT.grain-work beside the output.
std::filesystem::path run_work_dir(const RunArgs& args);

}  // namespace grain::tools

// The options of `grain run`, which `grain slurm` takes as well: its jobs are `grain run` with the same options and
// --stage (run_command.cpp holds the parsing and the job).
#pragma once

#include <array>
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
  ElementsArgs elements;  ///< --swatch: the elements step after the plan (it goes with --stage plan)
  MaskArgs mask;          ///< the mask step after the plan (it goes with --stage plan too)
  ApplyArgs apply;
  std::vector<std::string> attributes;
  PreviewArgs preview;
  bool keep_work = false, check = false, quiet = false;
  int threads = 0;
};

/// The job's stages in order, as --stage names them and the work folder's manifest records them (the texture step
/// goes with the plan).
enum class JobStage { Ingest, Normals, Label, Plan, Apply, Merge };
inline constexpr std::array<const char*, 6> kJobStageNames{"ingest", "normals", "label", "plan", "apply", "merge"};
constexpr const char* job_stage_name(JobStage stage) { return kJobStageNames[static_cast<std::size_t>(stage)]; }

/// Every option of `grain run` on `cmd`, --stage and --tiles included.
void add_run_options(CLI::App* cmd, RunArgs& args);

/// What the options decide before any work, each checked: the output's format, the budget and the displacement rule.
struct RunSettings {
  streaming::ExportFormat format = streaming::ExportFormat::Stl;
  std::uint64_t memory_bytes = 0;
  DisplacementRule rule;
  double pixel_size_mm = 0;  ///< the texture's pitch on the part (before --grain-scale): given, the file's, or the built-in's
};
/// The settings, after what `grain run` refuses before any work: the output's format and folder, PLY attributes,
/// the preview's view, --memory, the apply and plan options, the texture's pixel size. Errors: InvalidArgument or Io naming the option or file.
Result<RunSettings> run_settings(const RunArgs& args);
/// The work folder: --work, or OUTPUT.grain-work beside the output.
std::filesystem::path run_work_dir(const RunArgs& args);

}  // namespace grain::tools

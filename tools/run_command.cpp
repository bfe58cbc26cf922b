// `grain run INPUT -o OUTPUT`: the whole job: ingest, normals, label, plan, apply, merge (and the preview, the check and
// the report), in a work folder beside the output that a second run with the same arguments resumes.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "grain/core/mask.hpp"
#include "grain/core/procedural_grain.hpp"
#include "grain/io/atomic_file.hpp"
#include "grain/io/height_map_io.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/merge.hpp"
#include "grain/streaming/ingest.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/normals.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/stage_support.hpp"
#include "preview_output.hpp"
#include "progress.hpp"
#include "run_args.hpp"
#include "seam_report.hpp"
#include "stage_meter.hpp"
#include "stage_options.hpp"

namespace grain::tools {

namespace {

using nlohmann::ordered_json;

/// The embedded default grain: the procedural leather at 0.05 mm a pixel, 2048 px (102 mm) square.
constexpr double kDefaultPixelMm = 0.05;
constexpr std::int32_t kDefaultTexturePx = 2048;
/// Without --edge, triangles are refined to this many texture pixels: a vertex every two pixels or closer, so the
/// displaced surface carries the grain rather than a few samples of it on a coarse CAD triangulation.
constexpr double kDefaultEdgePixels = 2.0;

Result<std::optional<JobStage>> parse_job_stage(const std::string& name) {
  if (name.empty()) return std::optional<JobStage>{};
  auto stage = streaming::detail::parse_named(name, "--stage",
                                              {JobStage::Ingest, JobStage::Normals, JobStage::Label, JobStage::Plan,
                                               JobStage::Apply, JobStage::Merge},
                                              job_stage_name);
  GRAIN_TRY(stage);
  return std::optional(stage.value());
}

// --stage S needs the stage before S recorded as done in the work folder: the stages of a split job run in order.
Status require_previous_stage(const std::filesystem::path& work, JobStage stage) {
  const char* previous = kJobStageNames[static_cast<std::size_t>(stage) - 1];
  auto manifest = streaming::read_manifest(work);
  if (manifest.ok() && manifest.value().is_stage_done(previous)) return {};
  return error_in(ErrorCode::InvalidArgument, work.string(),
                  std::string("--stage ") + job_stage_name(stage) + " needs the " + previous +
                      " stage finished first (run the stages in order: --stage " + previous + ")");
}

/// One stage as the report gives it.
struct StageResult {
  StageFigures figures;
  bool already_done = false;
};

/// What the run gathered for its summary and report.
struct RunRecord {
  std::filesystem::path work, texture;
  double pixel_size_mm = 0;
  double edge_mm = 0;  ///< the edge length ingest refines to
  bool default_texture = false;
  std::vector<StageResult> stages;
  std::optional<streaming::MergeReport> merged;
  std::optional<streaming::SeamExcess> seam;  ///< from apply
  std::optional<MeshStatistics> check;
};

// OUT.stl -> OUT.stl.grain-work beside it: the same arguments find the same folder, so a killed run resumes.
std::filesystem::path default_work_dir(const std::filesystem::path& output) {
  std::filesystem::path dir = output;
  dir += ".grain-work";
  return dir;
}

// The built-in leather in WORK/inputs (a folder ingest leaves alone), made once: true when it was already there.
Result<bool> make_default_texture(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) return true;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (ec) return io_error(path.parent_path(), "cannot create the folder", ec.value());
  ProceduralGrainOptions o;
  o.kind = ProceduralGrainKind::Leather;
  o.size_px = kDefaultTexturePx;
  o.pixel_pitch_mm = kDefaultPixelMm;
  o.seed = 1;
  auto map = make_procedural_grain(o);
  GRAIN_TRY(map);
  // Uncompressed: read back by the plan at once, and ZIP was a fifth of the stage.
  GRAIN_TRY(io::write_height_map_exr(path, map.value(), io::ExrCompression::None));
  return false;
}

// Runs one stage under a meter and a progress display; `body` gets the display and returns already_done.
template <class Body>
Status run_stage(const RunArgs& args, RunRecord& record, const char* name, Body body) {
  ProgressDisplay display(name, progress_mode(args.quiet));
  StageMeter meter(name);
  auto done = body(display);
  display.close();
  GRAIN_TRY(done);
  record.stages.push_back({meter.stop(), done.value()});
  if (done.value()) display.note("already done with these inputs and parameters; kept");
  return {};
}

// What the stages after ingest share in a run: the work folder, the budget and the progress display.
template <class Options>
void set_run_context(Options& o, const RunRecord& record, std::uint64_t memory, ProgressDisplay& display) {
  o.work_dir = record.work;
  o.memory_budget_bytes = memory;
  o.on_progress = display.callback();
  o.is_cancelled = stop_requested;
  if constexpr (requires { o.on_phase_done; }) o.on_phase_done = display.phase_done_callback();
}

Status run_ingest(const RunArgs& args, std::uint64_t memory, RunRecord& record) {
  return run_stage(args, record, "ingest", [&](ProgressDisplay& display) -> Result<bool> {
    streaming::IngestOptions o = ingest_options(args.ingest);
    o.edge_length_mm = record.edge_mm;
    o.input = args.input;
    o.work_dir = record.work;
    o.memory_budget_bytes = memory;
    o.on_progress = display.callback();
    o.is_cancelled = stop_requested;
    o.on_pass_done = display.phase_done_callback();
    auto r = streaming::ingest_mesh(o);
    GRAIN_TRY(r);
    return r.value().already_done;
  });
}

Status run_normals(const RunArgs& args, std::uint64_t memory, RunRecord& record) {
  return run_stage(args, record, "normals", [&](ProgressDisplay& display) -> Result<bool> {
    streaming::NormalsOptions o;
    set_run_context(o, record, memory, display);
    o.smoothing_passes = args.smoothing_passes;
    auto r = streaming::compute_normals(o);
    GRAIN_TRY(r);
    return r.value().already_done;
  });
}

// The plan's options as run gives them: --eject auto without --eject-draft takes the draft of --depth under
// --draft-rule (none when the rule is off). `rule` is run_settings()'s, so a scan's depth is read once.
Result<streaming::PlanOptions> run_plan_options(const RunArgs& args, const DisplacementRule& rule) {
  auto o = plan_options(args.plan);
  GRAIN_TRY(o);
  set_grain_depth(o.value(), rule);
  o.value().label.grain_mask_tolerance_mm = args.mask.tolerance_mm;
  std::optional<double>& draft = o.value().label.eject_auto_draft_deg;
  if (draft && !args.plan.label.eject_draft_deg) {
    draft = rule.draft_deg_per_mm ? rule.depth_mm * *rule.draft_deg_per_mm : 0.0;
    if (!(*draft < 90)) {
      return error_in(ErrorCode::InvalidArgument, "--eject auto",
                      "needs a draft under 90 degrees, and --depth x --draft-rule is " + std::to_string(*draft));
    }
  }
  return o;
}

// The label stage on its own, with the plan's label options, so the report times it apart; the plan then finds it
// done with the same parameters.
Status run_label(const RunArgs& args, std::uint64_t memory, const DisplacementRule& rule, RunRecord& record) {
  return run_stage(args, record, "label", [&](ProgressDisplay& display) -> Result<bool> {
    auto o = run_plan_options(args, rule);
    GRAIN_TRY(o);
    streaming::LabelOptions label = o.value().label;
    set_run_context(label, record, memory, display);
    auto r = streaming::label_regions(label);
    GRAIN_TRY(r);
    if (r.value().record.pull) display.note(describe_pull(*r.value().record.pull));
    return r.value().already_done;
  });
}

Status run_plan(const RunArgs& args, std::uint64_t memory, const DisplacementRule& rule, RunRecord& record) {
  return run_stage(args, record, "plan", [&](ProgressDisplay& display) -> Result<bool> {
    auto o = run_plan_options(args, rule);
    GRAIN_TRY(o);
    set_run_context(o.value(), record, memory, display);
    o.value().texture = record.texture;
    o.value().pixel_size_mm = record.pixel_size_mm;
    // The built-in leather is periodic with its image (every noise layer is): it tiles as it is.
    o.value().texture_tiles = o.value().texture_tiles || record.default_texture;
    auto r = streaming::plan_quilting(o.value());
    GRAIN_TRY(r);
    display.note(describe_tiled_texture(r.value().record));
    display.note(describe_band(r.value().record));
    if (!r.value().record.parameters.grains.empty()) display.note(describe_grains(r.value().record));
    return r.value().already_done;
  });
}

Status run_elements(const RunArgs& args, std::uint64_t memory, const DisplacementRule& rule, RunRecord& record) {
  return run_stage(args, record, "elements", [&](ProgressDisplay& display) -> Result<bool> {
    streaming::ElementsOptions o = elements_options(args.elements);
    set_run_context(o, record, memory, display);
    o.draft_deg_per_mm = rule.draft_deg_per_mm;
    o.seed = args.plan.seed;
    auto r = streaming::quilt_die_elements(o);
    GRAIN_TRY(r);
    display.note(describe_elements(r.value().record));
    return r.value().already_done;
  });
}

Status run_mask(const RunArgs& args, std::uint64_t memory, RunRecord& record) {
  return run_stage(args, record, "mask", [&](ProgressDisplay& display) -> Result<bool> {
    streaming::MaskOptions o = mask_options(args.mask);
    set_run_context(o, record, memory, display);
    auto r = streaming::mask_grain(o);
    GRAIN_TRY(r);
    display.note(describe_mask(r.value().record));
    return r.value().already_done;
  });
}

Status run_apply(const RunArgs& args, std::uint64_t memory, const DisplacementRule& rule, RunRecord& record) {
  return run_stage(args, record, "apply", [&](ProgressDisplay& display) -> Result<bool> {
    streaming::ApplyOptions o;
    set_run_context(o, record, memory, display);
    o.rule = rule;
    o.elements = !args.elements.swatch.empty();
    o.masked = args.mask.any();
    auto blend = element_blend(args.apply);
    GRAIN_TRY(blend);
    o.element_blend = blend.value();
    GRAIN_TRY(set_tile_selection(args.tiles, o));
    auto r = streaming::apply_displacement(o);
    GRAIN_TRY(r);
    record.seam = r.value().seam_excess;
    return r.value().tiles_applied == 0;
  });
}

Status run_merge(const RunArgs& args, streaming::ExportFormat format, RunRecord& record) {
  return run_stage(args, record, "merge", [&](ProgressDisplay& display) -> Result<bool> {
    streaming::MergeOptions o;
    o.work_dir = record.work;
    o.output = args.output;
    o.format = format;
    GRAIN_TRY(parse_attributes(args.attributes, o));
    o.on_progress = display.callback();
    o.is_cancelled = stop_requested;
    std::optional<PreviewOutput> preview;
    if (!args.preview.path.empty()) {
      auto made = make_preview(args.preview, record.work);
      GRAIN_TRY(made);
      preview.emplace(std::move(made).value());
      o.on_tile = [&preview](const streaming::Tile& tile) { preview->draw_tile(tile); };
    }
    auto r = streaming::merge_applied(o);
    GRAIN_TRY(r);
    if (preview) GRAIN_TRY(preview->write(args.preview.path));
    record.merged = r.value();
    return false;
  });
}

// The output read back beside the tiles it was merged from, in the budget (streaming::check_merged_output).
Status run_check(const RunArgs& args, std::uint64_t memory, RunRecord& record) {
  return run_stage(args, record, "check", [&](ProgressDisplay& display) -> Result<bool> {
    streaming::CheckOptions o;
    set_run_context(o, record, memory, display);
    o.output = args.output;
    auto r = streaming::check_merged_output(o);
    GRAIN_TRY(r);
    record.check = r.value();
    return false;
  });
}

ordered_json stage_json(const StageResult& s) {
  const StageFigures& f = s.figures;
  return {{"stage", f.stage},
          {"already_done", s.already_done},
          {"wall_seconds", f.wall_seconds},
          {"cpu_seconds", f.cpu_seconds},
          {"peak_rss_bytes", f.peak_rss_bytes},
          {"peak_is_process_peak", f.peak_is_process_peak},
          {"bytes_read", f.bytes_read},
          {"bytes_written", f.bytes_written}};
}

ordered_json output_json(const RunArgs& args, const streaming::MergeReport& m,
                         const std::optional<streaming::SeamExcess>& seam) {
  const streaming::ApplyFigures& f = m.figures;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(args.output, ec);
  return {{"path", args.output},
          {"bytes", ec ? 0 : bytes},
          {"triangles", m.written.triangles},
          {"vertices", f.vertices},
          {"displacement_min_mm", f.offset_min_mm},
          {"displacement_max_mm", f.offset_max_mm},
          {"displacement_mean_mm", f.offset_mean_mm()},
          {"area_mm2", f.area_mm2},
          {"reduced_depth_area_mm2", f.reduced_area_mm2},
          {"reduced_depth_vertices", f.reduced_vertices},
          {"element_vertices", f.element_vertices},
          {"element_reduced_vertices", f.element_reduced_vertices},
          {"element_blend", m.parameters.elements_hash != 0
                                ? ordered_json(std::string(element_blend_name(m.parameters.element_blend)))
                                : ordered_json(nullptr)},
          {"depth_mm", m.parameters.depth_mm},
          {"base", std::string(grain_base_name(m.parameters.base))},
          {"invert", m.parameters.invert},
          {"draft_deg_per_mm", m.parameters.draft_deg_per_mm ? ordered_json(*m.parameters.draft_deg_per_mm)
                                                             : ordered_json(nullptr)},
          {"seam_excess", seam ? seam_excess_json(*seam) : ordered_json(nullptr)}};
}

ordered_json check_json(const std::optional<MeshStatistics>& check) {
  if (!check) return nullptr;
  const MeshStatistics& s = *check;
  return {{"triangles", s.triangle_count},
          {"vertices", s.vertex_count},
          {"boundary_edges", s.boundary_edge_count},
          {"non_manifold_edges", s.non_manifold_edge_count},
          {"orientation_inconsistent_edges", s.orientation_inconsistent_edge_count},
          {"boundary_loops", s.boundary_loop_count},
          {"components", s.component_count},
          {"closed_manifold", s.is_closed_manifold()}};
}

// The report: stages, the plan (plan.json as it is: parameters, totals, the region table), the output, the check.
Status write_report(const RunArgs& args, const RunRecord& record) {
  ordered_json stages = ordered_json::array();
  for (const StageResult& s : record.stages) stages.push_back(stage_json(s));
  const auto record_json = [](const std::filesystem::path& path) {
    std::ifstream in(path);
    ordered_json j = ordered_json::parse(in, nullptr, false);
    return j.is_discarded() ? ordered_json(nullptr) : j;
  };
  const ordered_json plan = record_json(streaming::plan_path(record.work));
  const ordered_json regions = record_json(streaming::regions_path(record.work));
  const ordered_json pull = regions.is_object() && regions.contains("pull") ? regions["pull"] : ordered_json(nullptr);
  const ordered_json elements =
      args.elements.swatch.empty() ? ordered_json(nullptr) : record_json(streaming::elements_record_path(record.work));
  const ordered_json mask = args.mask.any() ? record_json(streaming::mask_record_path(record.work)) : ordered_json(nullptr);
  const ordered_json root = {
      {"grain_report", 1},
      {"input", args.input},
      {"work", record.work.string()},
      {"texture", {{"path", record.default_texture ? "built-in leather" : record.texture.string()},
                   {"pixel_size_mm", record.pixel_size_mm},
                   {"grain_angle_deg", args.plan.grain_angle_deg},
                   {"grain_scale", args.plan.grain_scale}}},
      {"edge_mm", record.edge_mm},
      {"stages", stages},
      {"pull", pull},
      {"plan", plan},
      {"elements", elements},
      {"mask", mask},
      {"output", record.merged ? output_json(args, *record.merged, record.seam) : ordered_json(nullptr)},
      {"check", check_json(record.check)}};
  auto file = io::AtomicFile::create(args.report);
  GRAIN_TRY(file);
  const std::string text = root.dump(1) + "\n";
  GRAIN_TRY(file.value().write(text));
  return file.value().commit();
}

void print_summary(const RunArgs& args, const RunRecord& record) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  double wall = 0;
  std::uint64_t peak = 0;
  for (const StageResult& s : record.stages) {
    wall += s.figures.wall_seconds;
    peak = std::max(peak, s.figures.peak_rss_bytes);
  }
  if (!record.merged) {  // --stage before merge
    std::printf("stage %s of %s -> %s done: %.1f s, peak RSS %.1f MB; work folder %s\n", args.stage.c_str(),
                args.input.c_str(), args.output.c_str(), wall, static_cast<double>(peak) / 1e6,
                record.work.string().c_str());
    return;
  }
  const streaming::MergeReport& m = *record.merged;
  const streaming::ApplyFigures& f = m.figures;
  std::printf("grained %s -> %s: %llu triangles, %llu vertices, displacement %.4f to %.4f mm (mean %.4f)\n",
              args.input.c_str(), args.output.c_str(), u(m.written.triangles), u(f.vertices), f.offset_min_mm,
              f.offset_max_mm, f.offset_mean_mm());
  if (m.parameters.draft_deg_per_mm) {
    std::printf("  draft rule %g deg/mm: depth reduced on %.1f of %.1f mm2 (%.2f %%)\n", *m.parameters.draft_deg_per_mm,
                f.reduced_area_mm2, f.area_mm2, f.area_mm2 > 0 ? 100.0 * f.reduced_area_mm2 / f.area_mm2 : 0.0);
  }
  if (record.seam) print_seam_excess(*record.seam);
  if (record.check) {
    const MeshStatistics& s = *record.check;
    std::printf("  check: %llu boundary edges, %llu non-manifold edges (%s)\n", u(s.boundary_edge_count),
                u(s.non_manifold_edge_count), s.is_closed_manifold() ? "closed manifold" : "not closed");
  }
  std::printf("  %.1f s in all, peak RSS %.1f MB", wall, static_cast<double>(peak) / 1e6);
  if (!args.preview.path.empty()) std::printf("; preview %s", args.preview.path.c_str());
  if (!args.report.empty()) std::printf("; report %s", args.report.c_str());
  std::printf("\n");
  if (args.keep_work) std::printf("  work folder kept: %s\n", record.work.string().c_str());
}

// Refusals that would otherwise come only after hours of work: the output's format, PLY attributes, the report.
Result<streaming::ExportFormat> check_outputs(const RunArgs& args) {
  auto format = streaming::export_format_for(args.output);
  GRAIN_TRY(format);
  streaming::MergeOptions attributes;
  GRAIN_TRY(parse_attributes(args.attributes, attributes));
  if (!args.attributes.empty() && format.value() != streaming::ExportFormat::Ply) {
    return error_in(ErrorCode::InvalidArgument, "--attributes", "need a .ply output");
  }
  if (!args.preview.path.empty()) GRAIN_TRY(parse_preview_view(args.preview.view));
  const std::filesystem::path folder = std::filesystem::absolute(args.output).parent_path();
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) {
    return error_in(ErrorCode::Io, args.output, "its folder does not exist");
  }
  return format;
}

Status run_all(const RunArgs& args, RunRecord& record) {
  auto only = parse_job_stage(args.stage);
  GRAIN_TRY(only);
  if (!args.tiles.empty() && only.value() != JobStage::Apply) {
    return error_in(ErrorCode::InvalidArgument, "--tiles", "goes with --stage apply");
  }
  const auto runs = [&](JobStage stage) { return !only.value() || *only.value() == stage; };
  auto settings = run_settings(args);
  GRAIN_TRY(settings);
  const std::uint64_t memory = settings.value().memory_bytes;
  record.work = run_work_dir(args);
  record.default_texture = args.plan.texture.empty();
  record.texture = record.default_texture ? record.work / "inputs" / "default-leather.exr"
                                          : std::filesystem::path(args.plan.texture);
  record.pixel_size_mm = settings.value().pixel_size_mm;
  record.edge_mm = args.ingest.edge_mm.value_or(kDefaultEdgePixels * record.pixel_size_mm * args.plan.grain_scale);
  if (only.value() && *only.value() != JobStage::Ingest) GRAIN_TRY(require_previous_stage(record.work, *only.value()));
  if (runs(JobStage::Ingest)) GRAIN_TRY(run_ingest(args, memory, record));
  if (runs(JobStage::Plan) && record.default_texture) {
    GRAIN_TRY(run_stage(args, record, "texture",
                        [&](ProgressDisplay&) { return make_default_texture(record.texture); }));
  }
  if (runs(JobStage::Normals)) GRAIN_TRY(run_normals(args, memory, record));
  if (runs(JobStage::Label)) GRAIN_TRY(run_label(args, memory, settings.value().rule, record));
  if (runs(JobStage::Plan)) GRAIN_TRY(run_plan(args, memory, settings.value().rule, record));
  if (runs(JobStage::Plan) && !args.elements.swatch.empty()) {
    GRAIN_TRY(run_elements(args, memory, settings.value().rule, record));
  }
  if (runs(JobStage::Plan) && args.mask.any()) GRAIN_TRY(run_mask(args, memory, record));
  if (runs(JobStage::Apply)) GRAIN_TRY(run_apply(args, memory, settings.value().rule, record));
  if (!runs(JobStage::Merge)) return {};
  GRAIN_TRY(run_merge(args, settings.value().format, record));
  if (args.check) GRAIN_TRY(run_check(args, memory, record));
  if (!args.report.empty()) GRAIN_TRY(write_report(args, record));
  return {};
}

int run_job(const RunArgs& args) {
  const auto threads = limit_threads(args.threads);
  RunRecord record;
  if (Status s = run_all(args, record); !s.ok()) {
    if (!record.work.empty()) {
      std::fprintf(stderr, "grain: the work folder %s is kept; the same command resumes from it\n",
                   record.work.string().c_str());
    }
    return report_error(s.error());
  }
  print_summary(args, record);
  if (record.merged && !args.keep_work) {
    std::error_code ec;
    std::filesystem::remove_all(record.work, ec);
    if (ec) std::fprintf(stderr, "grain: could not remove the work folder %s\n", record.work.string().c_str());
  }
  return kExitOk;
}

}  // namespace

Result<RunSettings> run_settings(const RunArgs& args) {
  auto format = check_outputs(args);
  GRAIN_TRY(format);
  auto memory = parse_byte_size(args.memory);
  GRAIN_TRY(memory);
  auto rule = displacement_rule(args.apply, args.plan.texture);
  GRAIN_TRY(rule);
  GRAIN_TRY(run_plan_options(args, rule.value()));  // the plan's options are checked before the long stages
  if (!args.elements.swatch.empty()) {
    GRAIN_TRY(streaming::read_die_swatch(args.elements.swatch, args.elements.scale));
  }
  GRAIN_TRY(element_blend(args.apply));
  for (const auto& [masks, option] : {std::pair{&args.mask.grain_only, "--grain-only"}, std::pair{&args.mask.no_grain, "--no-grain"}}) {
    for (const std::string& m : *masks) {
      auto spec = parse_mask(m, option);
      GRAIN_TRY(spec);
      std::error_code ec;
      if (spec.value().kind == MaskKind::Mesh && !std::filesystem::is_regular_file(spec.value().mesh_path, ec)) {
        return error_in(ErrorCode::Io, spec.value().mesh_path, std::string("the ") + option + " mesh is not a readable file");
      }
    }
  }
  for (const std::string& text : args.plan.grains) {  // a grain's files, before the long stages
    auto grain = parse_grain_spec(text, "--grain");
    GRAIN_TRY(grain);
    auto mask = parse_mask(grain.value().mask, "--grain");
    GRAIN_TRY(mask);
    std::error_code ec;
    if (mask.value().kind == MaskKind::Mesh && !std::filesystem::is_regular_file(mask.value().mesh_path, ec)) {
      return error_in(ErrorCode::Io, mask.value().mesh_path, "the --grain mask mesh is not a readable file");
    }
    if (!std::filesystem::is_regular_file(grain.value().texture, ec)) {
      return error_in(ErrorCode::Io, grain.value().texture, "the --grain texture is not a readable file");
    }
    if (grain.value().pixel_size_mm == 0 || !grain.value().depth_mm) {  // what it must store: one read
      auto loaded = io::read_height_map(grain.value().texture);
      GRAIN_TRY(loaded);
      const io::HeightMapInfo& info = loaded.value().info;
      if (grain.value().pixel_size_mm == 0 && !(info.pitch_from_file && loaded.value().map.pixel_pitch_mm() > 0)) {
        return error_in(ErrorCode::InvalidArgument, "--grain",
                        grain.value().texture + " stores no pixel size: give the grain's in mm");
      }
      if (!grain.value().depth_mm && !(info.depth_mm > 0)) {
        return error_in(ErrorCode::InvalidArgument, "--grain",
                        grain.value().texture + " is not a metrology scan (X3P) with relief: give the depth in mm");
      }
    }
  }
  double pixel_size_mm = args.plan.texture.empty() ? kDefaultPixelMm : args.plan.pixel_size_mm;
  if (!(pixel_size_mm > 0)) {  // the texture file's own (an X3P scan's spacing)
    auto pitch = texture_pitch_mm(args.plan.texture);
    GRAIN_TRY(pitch);
    pixel_size_mm = pitch.value();
  }
  return RunSettings{format.value(), memory.value(), rule.value(), pixel_size_mm};
}

std::filesystem::path run_work_dir(const RunArgs& args) {
  return args.work.empty() ? default_work_dir(args.output) : std::filesystem::path(args.work);
}

void add_run_options(CLI::App* cmd, RunArgs& args) {
  cmd->add_option("input", args.input,
                  "The part's surface mesh (STL, PLY, OBJ), or a body list (.bodies: a line NAME=PATH per body, the "
                  "part in separate files; group:NAME masks select a body)")
      ->required();
  cmd->add_option("-o,--output", args.output, "The grained mesh: .stl (binary) or .ply (binary, indexed)")
      ->required();
  add_ingest_options(cmd, args.ingest);
  cmd->get_option("--edge")->description(
      "Refine to triangle edges of at most this many mm (default: two texture pixels on the part, 0.1 mm for "
      "the built-in leather at --grain-scale 1, so the mesh can carry the grain)");
  cmd->add_option("--smoothing-passes", args.smoothing_passes, "Laplacian smoothing passes of the normal field")
      ->check(CLI::Range(0u, streaming::kMaxSmoothingPasses))
      ->capture_default_str();
  add_plan_options(cmd, args.plan, false);
  cmd->get_option("--texture")
      ->description("The grain height map (PNG, EXR, TIFF, JPEG) or metrology scan (X3P); default: the built-in "
                    "leather, 0.05 mm a pixel");
  add_elements_options(cmd, args.elements, false);
  add_mask_options(cmd, args.mask);
  add_apply_options(cmd, args.apply);
  add_attributes_option(cmd, args.attributes);
  add_preview_options(cmd, args.preview);
  cmd->add_option("--report", args.report, "Write a JSON report: per stage time, memory and bytes; the plan; the "
                                           "output's counts, displacement and seam_excess; the check");
  cmd->add_flag("--check", args.check,
                "Read the output back beside the tiles it came from and count what welding it would give: vertices, "
                "boundary, non-manifold and inconsistent edges, loops, components (within --memory: 8 B a vertex "
                "and a spill to the work folder)");
  cmd->add_option("--work", args.work, "Work folder (default: OUTPUT.grain-work beside the output); a killed run "
                                       "resumes from it");
  cmd->add_flag("--keep-work", args.keep_work, "Keep the work folder after success (it is removed by default)");
  cmd->add_option("--memory", args.memory, "Memory budget, e.g. 512M or 2G (at least 64M)")->capture_default_str();
  cmd->add_option("--threads", args.threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--stage", args.stage,
                  "Only this stage of the job (ingest, normals, label, plan, apply, merge), the one before it "
                  "finished in the work folder: what `grain slurm`'s jobs run. --report, --preview and --check go "
                  "with merge, which also removes the work folder unless --keep-work");
  cmd->add_option("--tiles", args.tiles, std::string(kTilesHelp) + "; with --stage apply");
  add_quiet_option(cmd, args.quiet);
}

void register_run(CLI::App& app, Action& action) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "The whole job: ingest, normals, label, plan, apply and merge a part into a grained STL or PLY");
  add_run_options(cmd, *args);
  cmd->callback([args, &action] { action = [args] { return run_job(*args); }; });
}

}  // namespace grain::tools

// `grain slurm INPUT -o OUTPUT [run options] [Slurm options]`: the job of `grain run` as a graph of Slurm jobs, one
// per stage, each `grain run ... --stage S` with the same options on a work folder that every node sees; apply is a
// job array over parts of the tiles. Stages the work folder records as done are not submitted again.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "command.hpp"
#include "grain/io/atomic_file.hpp"
#include "grain/streaming/manifest.hpp"
#include "run_args.hpp"

extern char** environ;

namespace grain::tools {

namespace {

struct SlurmArgs {
  RunArgs run;
  std::uint32_t tasks = 8, max_running = 0;
  std::string partition, time, account;
  std::vector<std::string> sbatch_args;
  bool dry_run = false, wait = false;
};

/// A stage's job: its script and, once submitted, its id.
struct StageJob {
  std::string stage;
  std::filesystem::path script;
  std::string log_pattern;
  std::string id;
};

/// The stage that runs as a job array over parts of the tiles.
constexpr std::string_view kArrayStage = job_stage_name(JobStage::Apply);

/// What every job script runs: this grain (its absolute path, which the nodes must share), in the folder of the
/// submission, with the options the user gave but grain slurm's own.
struct JobCommand {
  std::filesystem::path grain, folder;
  std::vector<std::string> run_words;
};

std::string shell_quote(std::string_view text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

std::string joined(const std::vector<std::string>& words, const char* separator) {
  std::string line;
  for (const std::string& w : words) line += (line.empty() ? "" : separator) + w;
  return line;
}

// Runs argv[0] from PATH with the arguments and returns what it printed on stdout; its stderr goes to ours.
// Errors: Io naming the command when it cannot start or exits with a failure.
Result<std::string> captured_output(const std::vector<std::string>& argv) {
  int fds[2];
  if (::pipe(fds) != 0) return io_error(argv[0], "cannot make a pipe", errno);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = ::posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (spawned != 0) {
    ::close(fds[0]);
    return io_error(argv[0], "cannot run it (grain slurm needs Slurm's client commands on PATH)", spawned);
  }
  std::string out;
  char buffer[4096];
  ssize_t got = 0;
  while ((got = ::read(fds[0], buffer, sizeof buffer)) > 0 || (got < 0 && errno == EINTR)) {
    if (got > 0) out.append(buffer, static_cast<std::size_t>(got));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    return error_in(ErrorCode::Io, argv[0],
                    "failed (exit " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                        "): " + joined(argv, " "));
  }
  return out;
}

// The command line of the jobs: every option the user gave `grain slurm`, but its own, in the form `--name=value`
// (one per value) or `--flag`, the input first.
std::vector<std::string> run_arguments(const CLI::App& cmd, const std::set<const CLI::Option*>& slurm_only) {
  std::vector<std::string> words;
  for (const CLI::Option* opt : cmd.get_options()) {
    if (slurm_only.count(opt) != 0 || opt->count() == 0) continue;
    if (opt->get_positional()) {  // the input
      words.insert(words.begin(), opt->results().begin(), opt->results().end());
      continue;
    }
    const std::string name = "--" + opt->get_lnames().front();
    if (opt->get_expected_min() == 0) {
      for (std::size_t i = 0; i < opt->count(); ++i) words.push_back(name);
    } else {
      for (const std::string& value : opt->results()) words.push_back(name + "=" + value);
    }
  }
  return words;
}

// WORK.slurm beside the work folder (which holds only what the stages write): the scripts, logs and job ids.
std::filesystem::path slurm_dir(const std::filesystem::path& work) {
  std::filesystem::path dir = std::filesystem::absolute(work).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  dir += ".slurm";
  return dir;
}

// The stages still to run: those after the last one the work folder records as done (merge always).
std::vector<std::string> stages_to_run(const std::filesystem::path& work) {
  std::size_t first = 0;
  auto manifest = streaming::read_manifest(work);
  if (manifest.ok()) {
    while (first + 1 < kJobStageNames.size() && manifest.value().is_stage_done(kJobStageNames[first])) ++first;
  }
  return {kJobStageNames.begin() + static_cast<std::ptrdiff_t>(first), kJobStageNames.end()};
}

// What a job asks of a node: the budget bounds the tile data; code, texture and allocator slack come on top.
std::uint64_t memory_request_mib(std::uint64_t budget_bytes) {
  const std::uint64_t mib = std::uint64_t{1} << 20;
  return (budget_bytes / 4 * 5 + mib - 1) / mib + 256;
}

std::string array_range(const SlurmArgs& a) {
  std::string range = "0-" + std::to_string(a.tasks - 1);
  if (a.max_running > 0) range += "%" + std::to_string(a.max_running);
  return range;
}

Result<JobCommand> job_command(std::vector<std::string> run_words) {
  std::error_code ec;
  std::filesystem::path grain = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return io_error("/proc/self/exe", "cannot find the grain executable", ec.value());
  return JobCommand{std::move(grain), std::filesystem::current_path(), std::move(run_words)};
}

Result<StageJob> write_script(const SlurmArgs& a, const std::filesystem::path& dir, const std::string& stage,
                              const JobCommand& command, std::uint64_t memory_mib) {
  StageJob job{stage, dir / (stage + ".sh"), {}, {}};
  const bool array = stage == kArrayStage;
  job.log_pattern = (dir / "logs" / (stage + (array ? "_%A_%a.log" : "_%j.log"))).string();
  std::ostringstream s;
  s << "#!/bin/sh\n"
    << "# Written by grain slurm: the " << stage << " stage of " << a.run.input << " -> " << a.run.output
    << ". Resubmit with the same grain slurm command; it continues the work folder.\n"
    << "#SBATCH --job-name=grain-" << stage << "\n"
    << "#SBATCH --output=" << job.log_pattern << "\n"
    << "#SBATCH --mem=" << memory_mib << "M\n"
    << "#SBATCH --requeue\n"
    << "#SBATCH --chdir=" << command.folder.string() << "\n";
  if (array) s << "#SBATCH --array=" << array_range(a) << "\n";
  if (a.run.threads > 0) s << "#SBATCH --cpus-per-task=" << a.run.threads << "\n";
  if (!a.partition.empty()) s << "#SBATCH --partition=" << a.partition << "\n";
  if (!a.time.empty()) s << "#SBATCH --time=" << a.time << "\n";
  if (!a.account.empty()) s << "#SBATCH --account=" << a.account << "\n";
  s << "exec " << shell_quote(command.grain.string()) << " run";
  for (const std::string& w : command.run_words) s << " " << shell_quote(w);
  s << " --stage " << stage;
  if (array) s << " --tiles \"$SLURM_ARRAY_TASK_ID/" << a.tasks << "\"";
  s << "\n";
  auto file = io::AtomicFile::create(job.script);
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(s.str()));
  GRAIN_TRY(file.value().commit());
  std::error_code ec;
  std::filesystem::permissions(job.script, std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
                                               std::filesystem::perms::group_exec | std::filesystem::perms::others_read |
                                               std::filesystem::perms::others_exec,
                               ec);
  return job;
}

std::vector<std::string> sbatch_command(const SlurmArgs& a, const StageJob& job, const std::string& after) {
  std::vector<std::string> argv{"sbatch", "--parsable"};
  if (!after.empty()) {
    argv.push_back("--dependency=afterok:" + after);
    argv.push_back("--kill-on-invalid-dep=yes");
  }
  argv.insert(argv.end(), a.sbatch_args.begin(), a.sbatch_args.end());
  argv.push_back(job.script.string());
  return argv;
}

std::filesystem::path jobs_file(const std::filesystem::path& dir) { return dir / "jobs.txt"; }

// The ids of the last submission (a line "stage id" each).
std::vector<std::string> recorded_job_ids(const std::filesystem::path& dir) {
  std::vector<std::string> ids;
  std::ifstream in(jobs_file(dir));
  std::string stage, id;
  while (in >> stage >> id) ids.push_back(id);
  return ids;
}

// Of `ids`, those Slurm still has queued or running (array jobs by their array id).
Result<std::vector<std::string>> queued_jobs(const std::vector<std::string>& ids) {
  if (ids.empty()) return std::vector<std::string>{};
  auto listed = captured_output({"squeue", "--noheader", "--format=%F"});
  GRAIN_TRY(listed);
  std::set<std::string> queued;
  std::istringstream lines(listed.value());
  for (std::string id; lines >> id;) queued.insert(id);
  std::vector<std::string> still;
  for (const std::string& id : ids) {
    if (queued.count(id) != 0) still.push_back(id);
  }
  return still;
}

Status record_jobs(const std::filesystem::path& dir, const std::vector<StageJob>& jobs) {
  std::string text;
  for (const StageJob& j : jobs) text += j.stage + " " + j.id + "\n";
  auto file = io::AtomicFile::create(jobs_file(dir));
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(text));
  return file.value().commit();
}

// "123" from sbatch --parsable's "123" or "123;cluster".
std::string job_id_of(const std::string& printed) { return printed.substr(0, printed.find_first_of(";\n")); }

// scancel of the jobs submitted so far, when a later sbatch failed: no longer queued, they let the same command
// submit the graph again once the cause is fixed.
void cancel_jobs(const std::vector<StageJob>& jobs) {
  if (jobs.empty()) return;
  std::vector<std::string> argv{"scancel"};
  for (const StageJob& j : jobs) argv.push_back(j.id);
  if (captured_output(argv).ok()) {
    std::fprintf(stderr, "grain: cancelled the %zu jobs submitted before the failure\n", jobs.size());
  } else {
    std::fprintf(stderr, "grain: could not cancel the jobs submitted before the failure; scancel them by hand\n");
  }
}

// JobState=... of every job (array tasks each) that scontrol still knows of `id`.
std::vector<std::string> job_states(const std::string& id) {
  auto shown = captured_output({"scontrol", "--oneliner", "show", "job", id});
  std::vector<std::string> states;
  if (!shown.ok()) return states;
  std::istringstream lines(shown.value());
  for (std::string line; std::getline(lines, line);) {
    const std::size_t at = line.find("JobState=");
    if (at == std::string::npos) continue;
    states.push_back(line.substr(at + 9, line.find(' ', at) - at - 9));
  }
  return states;
}

// Waits until none of the jobs is queued or running; then whether the merge completed.
Result<bool> wait_for_jobs(const std::vector<StageJob>& jobs) {
  std::vector<std::string> ids;
  for (const StageJob& j : jobs) ids.push_back(j.id);
  for (;;) {
    auto still = queued_jobs(ids);
    GRAIN_TRY(still);
    if (still.value().empty()) break;
    if (stop_requested()) {
      return error_in(ErrorCode::Cancelled, "--wait", "stopped waiting; the jobs go on (squeue shows them)");
    }
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
  bool all_completed = true;
  for (const StageJob& j : jobs) {
    const std::vector<std::string> states = job_states(j.id);
    const bool completed = !states.empty() && std::all_of(states.begin(), states.end(), [](const std::string& s) {
      return s == "COMPLETED";
    });
    if (!completed) {
      all_completed = false;
      std::printf("  %-8s %s: %s (log %s)\n", j.stage.c_str(), j.id.c_str(),
                  states.empty() ? "unknown to scontrol" : joined(states, ",").c_str(), j.log_pattern.c_str());
    }
  }
  return all_completed;
}

void print_submitted(const SlurmArgs& a, const std::vector<StageJob>& jobs, const std::filesystem::path& work,
                     const std::filesystem::path& dir) {
  std::vector<std::string> ids;
  std::printf("submitted %zu jobs for %s -> %s (work folder %s, which every node must see):\n", jobs.size(),
              a.run.input.c_str(), a.run.output.c_str(), work.string().c_str());
  for (const StageJob& j : jobs) {
    ids.push_back(j.id);
    std::printf("  %-8s %s%s  log %s\n", j.stage.c_str(), j.id.c_str(),
                j.stage == kArrayStage ? (" (array " + array_range(a) + ")").c_str() : "", j.log_pattern.c_str());
  }
  const std::string list = joined(ids, ",");
  std::printf("follow: squeue -j %s; afterwards sacct -j %s (with accounting); cancel: scancel %s\n", list.c_str(),
              list.c_str(), list.c_str());
  std::printf("scripts and job ids in %s; after a failure the same grain slurm command continues\n",
              dir.string().c_str());
}

int submit_graph(const SlurmArgs& a, const std::vector<std::string>& run_words) {
  auto settings = run_settings(a.run);
  if (!settings.ok()) return report_error(settings.error());
  auto command = job_command(run_words);
  if (!command.ok()) return report_error(command.error());
  const std::filesystem::path work = run_work_dir(a.run);
  const std::filesystem::path dir = slurm_dir(work);
  std::error_code ec;
  std::filesystem::create_directories(dir / "logs", ec);
  if (ec) return report_error(io_error(dir / "logs", "cannot create the folder", ec.value()));
  if (!a.dry_run) {
    auto still = queued_jobs(recorded_job_ids(dir));
    if (!still.ok()) return report_error(still.error());
    if (!still.value().empty()) {
      return report_error(error_in(ErrorCode::InvalidArgument, work.string(),
                                   "jobs " + joined(still.value(), ",") +
                                       " of an earlier submission are still queued or running; wait for them or "
                                       "scancel them, then submit again"));
    }
  }
  const std::uint64_t memory_mib = memory_request_mib(settings.value().memory_bytes);
  std::vector<StageJob> jobs;
  std::string after;
  for (const std::string& stage : stages_to_run(work)) {
    auto job = write_script(a, dir, stage, command.value(), memory_mib);
    if (!job.ok()) return report_error(job.error());
    const std::vector<std::string> argv = sbatch_command(a, job.value(), after);
    if (a.dry_run) {
      std::printf("%s\n", joined(argv, " ").c_str());
      job.value().id = "$" + stage;
    } else {
      auto printed = captured_output(argv);
      if (!printed.ok()) {
        cancel_jobs(jobs);  // half a graph would only wait; the same command submits it whole again
        return report_error(printed.error());
      }
      job.value().id = job_id_of(printed.value());
    }
    after = job.value().id;
    jobs.push_back(std::move(job).value());
    if (!a.dry_run) {
      if (Status s = record_jobs(dir, jobs); !s.ok()) return report_error(s.error());
    }
  }
  if (a.dry_run) {
    std::printf("dry run: scripts written to %s, nothing submitted ($STAGE: the id sbatch prints for it)\n",
                dir.string().c_str());
    return kExitOk;
  }
  print_submitted(a, jobs, work, dir);
  if (!a.wait) return kExitOk;
  std::fflush(stdout);
  auto completed = wait_for_jobs(jobs);
  if (!completed.ok()) return report_error(completed.error());
  if (!completed.value()) {
    std::printf("the job did not finish; the same grain slurm command continues it\n");
    return kExitFailure;
  }
  std::printf("done: %s\n", a.run.output.c_str());
  return kExitOk;
}

}  // namespace

void register_slurm(CLI::App& app, Action& action) {
  auto args = std::make_shared<SlurmArgs>();
  CLI::App* cmd = app.add_subcommand(
      "slurm", "The job of `grain run` as Slurm jobs, one per stage (apply as a job array), submitted with sbatch "
               "one after another; the work folder must be on a file system that every node sees");
  add_run_options(cmd, args->run);
  // The jobs set these themselves.
  cmd->remove_option(cmd->get_option("--stage"));
  cmd->remove_option(cmd->get_option("--tiles"));
  std::set<const CLI::Option*> own{cmd->get_help_ptr()};
  own.insert(cmd->add_option("--tasks", args->tasks, "Array tasks of the apply stage, each a part of the tiles")
                 ->check(CLI::Range(1u, 100000u))
                 ->capture_default_str());
  own.insert(cmd->add_option("--max-running", args->max_running, "At most this many array tasks at once (0: no limit)"));
  own.insert(cmd->add_option("--partition", args->partition, "Slurm partition of every job"));
  own.insert(cmd->add_option("--time", args->time, "Time limit of every job (sbatch --time)"));
  own.insert(cmd->add_option("--account", args->account, "Slurm account of every job"));
  own.insert(cmd->add_option("--sbatch-arg", args->sbatch_args,
                             "One more argument to every sbatch, e.g. --sbatch-arg=--qos=high (repeatable)")
                 ->allow_extra_args(false));
  own.insert(cmd->add_flag("--dry-run", args->dry_run, "Write the job scripts and print the sbatch commands; submit nothing"));
  own.insert(cmd->add_flag("--wait", args->wait,
                           "Wait until every job has ended; exit 0 when the output is written, 1 when a job failed"));
  cmd->callback([args, cmd, own, &action] {
    const std::vector<std::string> words = run_arguments(*cmd, own);
    action = [args, words] { return submit_graph(*args, words); };
  });
}

}  // namespace grain::tools

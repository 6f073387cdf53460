// `vibrodem sweep` (a grid of runs as child processes) and `vibrodem study` (tools/study.sh).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <vector>

#include "sweep_commands.hpp"
#include "vibrodem/driver/cost_model.hpp"
#include "vibrodem/driver/sweep.hpp"
#include "vibrodem/driver/sweep_status.hpp"

namespace vibrodem::cli {

namespace fs = std::filesystem;

SweepCommands::SweepCommands(CLI::App& app) {
  sweep_ = app.add_subcommand("sweep", "Run a grid of scene overrides, several points at once");
  sweep_->add_option("sweep", sweep_file_, "Sweep file (TOML: base, output, frames, [set], [grid])")
      ->check(CLI::ExistingFile);
  sweep_->add_option("--jobs,-j", jobs_, "Points run at once (default: cores / threads-per-job)")
      ->check(CLI::Range(1, 1024));
  sweep_->add_option("--threads-per-job", threads_per_job_, "OpenMP threads of each point's run")
      ->check(CLI::Range(1, 256));
  sweep_->add_option("--output,-o", output_, "Output directory (default: the sweep file's output)");
  sweep_->add_flag("--dry-run", dry_run_, "Validate every point and print the plan; run nothing");
  sweep_->add_flag("--quiet", quiet_, "No per-point lines on stderr");
  sweep_->add_option("--cores", cores_, "With --dry-run: also predict the sweep on this many cores (MPI, 1 thread per rank)")
      ->check(CLI::Range(1, 1000000));
  sweep_->add_option("--cost-model", cost_model_, "Cost model file (default: found; docs/study.md, cost model)");
  sweep_->add_option("--status", status_dir_, "Report on the sweep output folder DIR (done, running, failed, left, ETA)");
  sweep_->add_flag("--points", status_points_, "With --status: a line per point");

  study_ = app.add_subcommand("study", "Run a study (sweep, figures, report) through tools/study.sh");
  study_->add_option("--output,-o", output_, "Folder for the sweep, figures and report (default: study)");
  CLI::Option* scale = study_->add_option(
      "--scale", scale_, "perf_configs/study/: reduced (study.toml, default), medium or paper");
  CLI::Option* quick = study_->add_flag("--quick", quick_, "The quick reduced grid (study_quick.toml, a few minutes)");
  study_->add_option("--sweep", study_sweep_, "Any study file (a sweep file) instead of a scale")
      ->check(CLI::ExistingFile)
      ->excludes(scale)
      ->excludes(quick);
  study_->add_flag("--dry-run", dry_run_, "Print the sweep's plan (vibrodem sweep FILE --dry-run); run nothing");
  study_->add_option("--jobs,-j", jobs_, "Points run at once (default: the number of cores)")
      ->check(CLI::Range(1, 1024));
  study_->add_option("--source", source_,
                     "vibrodem source tree holding tools/ and perf_configs/ (default: found from the binary)");
}

bool SweepCommands::selected() const { return sweep_->parsed() || study_->parsed(); }

int SweepCommands::run() const { return sweep_->parsed() ? run_sweep() : run_study(); }

int SweepCommands::run_sweep() const {
  try {
    if (!status_dir_.empty()) {
      if (!sweep_file_.empty()) {
        std::fprintf(stderr, "vibrodem: error: give either a sweep file or --status DIR, not both\n");
        return 2;
      }
      SweepStatusOptions so;
      so.points = status_points_;
      so.cost_model = cost_model_;
      print_sweep_status(status_dir_, so);
      return 0;
    }
    if (sweep_file_.empty()) {
      std::fprintf(stderr, "vibrodem: error: sweep: a sweep file is required (or --status DIR)\n");
      return 2;
    }
    const Sweep sweep = load_sweep(sweep_file_, output_);
    SweepOptions options;
    options.jobs = jobs_;
    options.threads_per_job = threads_per_job_;
    options.dry_run = dry_run_;
    options.quiet = quiet_;
    options.cost_model = cost_model_;
    options.cores = cores_;
    const SweepReport r = vibrodem::run_sweep(sweep, options);
    if (dry_run_) return 0;
    std::fprintf(stderr,
                 "vibrodem sweep: %zu points: %zu run, %zu already finished, %zu failed, %zu interrupted; %.1f s; "
                 "table %s\n",
                 r.points, r.ran, r.skipped, r.failed, r.interrupted, r.wall_seconds, r.table.c_str());
    if (r.signal != 0) return 128 + r.signal;  // like a run stopped by the signal (130, 143)
    return r.failed > 0 ? 4 : 0;
  } catch (const CostModelError& e) {
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    return 2;
  } catch (const SweepError& e) {
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    return 1;
  }
}

int SweepCommands::run_study() const {
  // Refused here (exit 2, like any command-line error) so that a typo does not start the
  // reduced study; tools/study.sh refuses the same way when run directly.
  if (!scale_.empty() && scale_ != "reduced" && scale_ != "medium" && scale_ != "paper") {
    std::fprintf(stderr, "vibrodem: error: unknown study scale '%s' (reduced, medium or paper; or --sweep FILE)\n",
                 scale_.c_str());
    return 2;
  }
  if (quick_ && !scale_.empty() && scale_ != "reduced") {
    std::fprintf(stderr, "vibrodem: error: --quick is the quick reduced study; it does not go with --scale %s\n",
                 scale_.c_str());
    return 2;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> roots;
  if (!source_.empty()) roots.push_back(source_);
  for (fs::path p = exe.parent_path(); !p.empty() && p != p.root_path(); p = p.parent_path()) roots.push_back(p);
  for (fs::path p = fs::current_path(); !p.empty() && p != p.root_path(); p = p.parent_path()) roots.push_back(p);
  fs::path script;
  for (const fs::path& root : roots)
    if (fs::is_regular_file(root / "tools/study.sh") && fs::is_directory(root / "perf_configs/study")) {
      script = root / "tools/study.sh";
      break;
    }
  if (script.empty()) {
    std::fprintf(stderr,
                 "vibrodem: error: cannot find tools/study.sh and perf_configs/study/ above %s or the "
                 "working directory; give --source DIR (the vibrodem source tree)\n",
                 exe.c_str());
    return 2;
  }
  std::vector<std::string> args = {"bash", script.string(), "--binary", exe.string(), "--output",
                                   output_.empty() ? "study" : output_};
  if (quick_) args.push_back("--quick");
  if (!scale_.empty()) args.insert(args.end(), {"--scale", scale_});
  if (!study_sweep_.empty()) args.insert(args.end(), {"--sweep", fs::absolute(study_sweep_).string()});
  if (dry_run_) args.push_back("--dry-run");
  if (jobs_ > 0) args.insert(args.end(), {"--jobs", std::to_string(jobs_)});
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execvp("bash", argv.data());
  std::perror("vibrodem: error: cannot run bash");
  return 1;
}

}  // namespace vibrodem::cli

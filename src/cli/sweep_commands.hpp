// The `sweep` and `study` subcommands, registered on the command line by main.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace vibrodem::cli {

class SweepCommands {
 public:
  explicit SweepCommands(CLI::App& app);  // adds the subcommands and their options
  bool selected() const;                  // after parsing: was sweep or study chosen?
  int run() const;                        // runs the chosen one; returns the exit status

 private:
  int run_sweep() const;
  int run_study() const;

  CLI::App* sweep_ = nullptr;
  CLI::App* study_ = nullptr;
  std::string sweep_file_, output_, source_;
  std::string scale_, study_sweep_;  // study: --scale, --sweep
  int jobs_ = 0, threads_per_job_ = 1;
  bool dry_run_ = false, quiet_ = false, quick_ = false;
  std::string cost_model_, status_dir_;  // --cost-model, --status
  int cores_ = 0;                        // --cores (dry run)
  bool status_points_ = false;           // --points
};

}  // namespace vibrodem::cli

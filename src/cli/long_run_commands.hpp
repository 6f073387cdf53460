// The long-run subcommands (`resume`, `features`) and the MPI hook of `sweep`, registered by main.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "vibrodem/driver/run.hpp"

namespace vibrodem::cli {

// Prints the one-line report of a finished, failed or interrupted run and returns the exit
// status: 0 done, 3 numerically wrong, 128 + signal when SIGINT/SIGTERM stopped it.
int report_run(const RunResult& r, const RunOptions& options);

class LongRunCommands {
 public:
  explicit LongRunCommands(CLI::App& app);  // adds resume, features, and sweep's MPI options
  bool selected() const;                    // after parsing: resume, features or an MPI sweep?
  int run() const;

 private:
  int run_resume() const;
  int run_features() const;

  CLI::App* resume_ = nullptr;
  CLI::App* features_ = nullptr;
  CLI::App* sweep_ = nullptr;
  std::string checkpoint_;
  double duration_ = 0.0, periods_ = 0.0;
  RunOptions options_;
  bool mpi_flag_ = false;
};

// src/cli/mpi_sweep.cpp: true when this process was started by an MPI launcher with more
// than one rank (or --mpi was given); runs the sweep over the ranks. Built without
// VIBRODEM_MPI it refuses with a message.
bool mpi_launched();
int run_mpi_sweep(const std::string& sweep_file, const std::string& output, int threads_per_job,
                  bool quiet);

}  // namespace vibrodem::cli

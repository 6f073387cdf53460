// The `export` subcommand: a scene or trajectory written in another program's format, chosen by --format.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace vibrodem::cli {

class ExportCommands {
 public:
  explicit ExportCommands(CLI::App& app);  // adds `export` and its options
  bool selected() const;                   // after parsing: was export chosen?
  int run() const;                         // writes the chosen format; returns the exit status

 private:
  CLI::App* export_ = nullptr;
  std::string input_, format_, output_, frames_;
  std::vector<std::string> sets_;
  int threads_ = 1;
  long long dump_every_ = 0;
};

}  // namespace vibrodem::cli

// `vibrodem export INPUT --format FORMAT -o OUT`: one table of formats, each with what it reads
// (a scene file, or later a trajectory) and the function that writes it (docs/lammps.md).
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "export_commands.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/io/lammps_deck.hpp"
#include "vibrodem/scene.hpp"

namespace vibrodem::cli {

namespace {

struct ExportRequest {
  std::string input, output;
  std::vector<std::string> sets;
  int threads = 1;
  long long dump_every = 0;
};

// LAMMPS input deck and data file of a scene's initial state (random pours are settled first).
int export_lammps_input(const ExportRequest& r) {
  const Scene scene = load_scene(r.input, r.sets);
  LammpsDeckOptions options;
  options.dump_every = r.dump_every;
  const LammpsDeck deck = write_lammps_deck(scene, make_initial_disks(scene, r.threads), r.output, options);
  std::fprintf(stderr, "vibrodem: wrote %s/in.vibrodem and %s/%s (%lld steps, a frame every %lld); run it with\n"
                       "  cd %s && lmp -in in.vibrodem\n",
               r.output.c_str(), r.output.c_str(), options.data_file.c_str(),
               static_cast<long long>(deck.steps), static_cast<long long>(deck.dump_every), r.output.c_str());
  std::fprintf(stderr, "vibrodem: differences from vibrodem (also in the deck's comment block):\n");
  for (const auto& u : deck.unmatched) std::fprintf(stderr, "  - %s\n", u.c_str());
  return 0;
}

struct Format {
  const char* name;
  const char* reads;  // what INPUT is
  const char* writes;
  int (*write)(const ExportRequest&);
};

// New formats (e.g. trajectories to extxyz or a LAMMPS dump) are one more row.
const Format kFormats[] = {
    {"lammps-input", "a scene (TOML)", "DIR/in.vibrodem and DIR/data.vibrodem: the same bed in LAMMPS",
     export_lammps_input},
};

}  // namespace

ExportCommands::ExportCommands(CLI::App& app) {
  std::string help = "Write a scene or trajectory in another program's format. Formats:";
  std::vector<std::string> names;
  for (const Format& f : kFormats) {
    help += std::string("\n  ") + f.name + " (INPUT: " + f.reads + "): " + f.writes;
    names.emplace_back(f.name);
  }
  export_ = app.add_subcommand("export", help);
  export_->add_option("input", input_, "Scene file (TOML) or trajectory, as the format needs")
      ->required()
      ->check(CLI::ExistingFile);
  export_->add_option("--format", format_, "Output format")->required()->check(CLI::IsMember(names));
  export_->add_option("-o,--output", output_, "Output (a directory for lammps-input)")->required();
  export_->add_option("--set", sets_, "Override a scene key: KEY=VALUE")->allow_extra_args(false);
  export_->add_option("--threads", threads_, "Threads for settling a random pour")->check(CLI::Range(1, 256));
  export_->add_option("--dump-every", dump_every_,
                      "lammps-input: steps between dump frames (default: measure.phases_per_period per period)")
      ->check(CLI::PositiveNumber);
}

bool ExportCommands::selected() const { return export_->parsed(); }

int ExportCommands::run() const {
  const ExportRequest request{input_, output_, sets_, threads_, dump_every_};
  try {
    for (const Format& f : kFormats)
      if (format_ == f.name) return f.write(request);
    std::fprintf(stderr, "vibrodem: error: unknown format %s\n", format_.c_str());
    return 2;
  } catch (const SceneError& e) {
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    return 2;
  } catch (const ExportError& e) {
    std::fprintf(stderr, "vibrodem: error: cannot export: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    return 1;
  }
}

}  // namespace vibrodem::cli

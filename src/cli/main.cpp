// vibrodem command line: run a scene, print its derived quantities.
#include <omp.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "export_commands.hpp"
#include "long_run_commands.hpp"
#include "sweep_commands.hpp"
#include "write_error_exit.hpp"
#include "vibrodem/driver/run.hpp"
#include "vibrodem/io/output_path.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/simulation.hpp"

namespace {

int cmd_info(const vibrodem::Scene& scene) {
  const vibrodem::Derived d = vibrodem::derive(scene);
  nlohmann::ordered_json j;
  j["scene"] = scene.source;
  j["particles"] = scene.particles.count;
  j["t_c"] = d.t_c;
  j["t_c_wall"] = d.t_c_wall;
  j["dt"] = d.dt;
  j["dt_limit"] = d.dt_limit;
  j["e_n"] = d.e_n;
  j["e_n_wall"] = d.e_n_wall;
  j["m_eff"] = d.m_eff;
  j["period"] = d.period;
  j["steps_per_period"] = d.steps_per_period;
  j["total_steps"] = d.total_steps;
  j["duration"] = d.duration;
  j["amplitude"] = d.amplitude;
  j["Gamma"] = d.gamma;
  j["K_m"] = d.k_m;
  j["N_l"] = d.n_layers;
  j["particle_mass"] = d.particle_mass;
  std::cout << j.dump(2) << "\n";
  return 0;
}

int cmd_run(const vibrodem::Scene& scene, vibrodem::RunOptions options) {
  options.handle_signals = true;  // SIGINT/SIGTERM: checkpoint and stop cleanly (exit 130/143)
  return vibrodem::cli::leave(vibrodem::cli::report_run(vibrodem::run_scene(scene, options), options));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vibrodem: 2D soft-disk DEM of vertically vibrated granular beds"};
  app.set_version_flag("--version", std::string(VIBRODEM_VERSION));
  app.require_subcommand(1);

  std::string scene_path;
  std::vector<std::string> sets;
  vibrodem::RunOptions options;

  CLI::App* run = app.add_subcommand("run", "Run a scene");
  run->add_option("scene", scene_path, "Scene file (TOML)")->required();  // load_scene says why a file cannot be read
  run->add_option("--set", sets, "Override a scene key: KEY=VALUE (dotted TOML key)")->allow_extra_args(false);
  run->add_option("--threads", options.threads,
                  "OpenMP threads (default: automatic, one thread or min(cores, bands), whichever "
                  "the run measures faster)")
      ->check(CLI::Range(1, 256));
  run->add_option("--output", options.output, "H5MD trajectory file (default: the scene's output.file)");
  run->add_option("--summary", options.summary, "Write a JSON summary of the run here");
  run->add_flag("--quiet", options.quiet, "No progress on stderr");

  CLI::App* info = app.add_subcommand("info", "Print a scene's derived quantities as JSON");
  info->add_option("scene", scene_path, "Scene file (TOML)")->required();  // load_scene says why a file cannot be read
  info->add_option("--set", sets, "Override a scene key: KEY=VALUE")->allow_extra_args(false);

  const vibrodem::cli::SweepCommands sweep_commands(app);
  const vibrodem::cli::LongRunCommands long_run_commands(app);  // resume, features, MPI sweep
  const vibrodem::cli::ExportCommands export_commands(app);      // export --format ...

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Issue 13: every command-line error exits 2 as README says (--help and --version: 0).
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (long_run_commands.selected()) return long_run_commands.run();
  if (sweep_commands.selected()) return sweep_commands.run();
  if (export_commands.selected()) return export_commands.run();
  try {
    const vibrodem::Scene scene = vibrodem::load_scene(scene_path, sets);
    if (*info) return cmd_info(scene);
    return cmd_run(scene, options);
  } catch (const vibrodem::SceneError& e) {
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    return 2;
  } catch (const vibrodem::io::OutputPathError& e) {  // issue 13: found before the run
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    return 2;
  } catch (const vibrodem::SimulationError& e) {  // issue 13: numerics failing at setup: 3, not 1
    std::fprintf(stderr, "vibrodem: error: the run went numerically wrong at its start: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    vibrodem::cli::exit_after_write_error(1);  // issue 13: HDF5 may crash at exit after a failed write
  }
}

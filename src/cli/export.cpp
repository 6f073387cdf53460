// `vibrodem export INPUT --format FORMAT [-o OUT]`: one table of formats, each with what it
// reads (a scene file or a trajectory) and the function that writes it (docs/lammps.md,
// docs/visualise.md).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "export_commands.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/io/h5md_reader.hpp"
#include "vibrodem/io/lammps_deck.hpp"
#include "vibrodem/io/output_path.hpp"
#include "vibrodem/io/xdmf.hpp"
#include "vibrodem/scene.hpp"

namespace vibrodem::cli {

namespace {

struct ExportRequest {
  std::string input, output;
  std::vector<std::string> sets;
  int threads = 1;
  long long dump_every = 0;
  std::string frames;  // python-slice-like A:B:S ("" = every frame)
};

// A refused request (exit 2): names the file and the problem.
struct RequestError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// --frames A:B:S (each part optional, negative counts from the end, S != 0) against F frames.
// Unlike a python slice, a bound outside the file is an error, and so is an empty selection.
std::vector<std::int64_t> select_frames(const std::string& spec, std::int64_t count, const std::string& file) {
  std::vector<std::int64_t> out;
  const auto bad = [&](const std::string& why) {
    return RequestError(file + ": --frames " + spec + ": " + why + " (the file has " + std::to_string(count) +
                        " frame" + (count == 1 ? "" : "s") +
                        (count > 0 ? ", 0.." + std::to_string(count - 1) : std::string()) + ")");
  };
  if (spec.empty()) {
    for (std::int64_t k = 0; k < count; ++k) out.push_back(k);
    if (out.empty()) throw RequestError(file + ": the trajectory has no frames");
    return out;
  }
  std::vector<std::string> parts(1);
  for (char c : spec) {
    if (c == ':') parts.emplace_back();
    else parts.back() += c;
  }
  if (parts.size() > 3) throw bad("not A, A:B or A:B:S");
  std::vector<bool> given(3, false);
  std::int64_t v[3] = {0, count, 1};
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].empty()) continue;
    std::size_t used = 0;
    long long x = 0;
    try {
      x = std::stoll(parts[i], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != parts[i].size() || used == 0) throw bad("\"" + parts[i] + "\" is not an integer");
    v[i] = x;
    given[i] = true;
  }
  if (v[2] == 0) throw bad("the step S must not be 0");
  const auto index = [&](std::int64_t k, bool end) {
    const std::int64_t i = k < 0 ? k + count : k;
    if (i < 0 || i > count || (!end && i == count)) throw bad("frame " + std::to_string(k) + " out of range");
    return i;
  };
  if (parts.size() == 1) {  // a single frame
    out.push_back(index(v[0], false));
    return out;
  }
  if (v[2] < 0 && !given[0]) v[0] = count - 1;
  const std::int64_t a = given[0] || v[2] > 0 ? index(v[0], false) : v[0];
  std::int64_t b = v[2] > 0 ? count : -1;
  if (given[1]) b = index(v[1], true);
  for (std::int64_t k = a; v[2] > 0 ? k < b : k > b; k += v[2]) out.push_back(k);
  if (out.empty()) throw bad("selects no frame");
  return out;
}

// Where the text goes: -o FILE (written atomically), "-" = stdout, default INPUT with `ext`.
std::string output_for(const ExportRequest& r, const char* ext) {
  if (!r.output.empty()) return r.output;
  return std::filesystem::path(r.input).replace_extension(ext).string();
}

void emit(const std::string& path, const std::string& text) {
  if (path == "-") {
    std::cout << text << std::flush;
    return;
  }
  io::write_text_atomically(path, text);
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

const char* const kElements[] = {
    "H",  "He", "Li", "Be", "B",  "C",  "N",  "O",  "F",  "Ne", "Na", "Mg", "Al", "Si", "P",  "S",  "Cl",
    "Ar", "K",  "Ca", "Sc", "Ti", "V",  "Cr", "Mn", "Fe", "Co", "Ni", "Cu", "Zn", "Ga", "Ge", "As", "Se",
    "Br", "Kr", "Rb", "Sr", "Y",  "Zr", "Nb", "Mo", "Tc", "Ru", "Rh", "Pd", "Ag", "Cd", "In", "Sn", "Sb",
    "Te", "I",  "Xe", "Cs", "Ba", "La", "Ce", "Pr", "Nd", "Pm", "Sm", "Eu", "Gd", "Tb", "Dy", "Ho", "Er",
    "Tm", "Yb", "Lu", "Hf", "Ta", "W",  "Re", "Os", "Ir", "Pt", "Au", "Hg", "Tl", "Pb", "Bi", "Po", "At",
    "Rn", "Fr", "Ra", "Ac", "Th", "Pa", "U",  "Np", "Pu", "Am", "Cm", "Bk", "Cf", "Es", "Fm", "Md", "No"};

// Extended XYZ (OVITO, ASE): one block per frame; (x, z) -> (x, y, 0), the box as Lattice with
// its lower corner as Origin. species: a symbol per disk size (H, He, ... in ascending radius;
// X when there are more sizes than symbols), type: the size index + 1.
int export_extxyz(const ExportRequest& r) {
  const H5mdTrajectory t(r.input);
  const std::vector<std::int64_t> picks = select_frames(r.frames, t.frames(), r.input);
  const std::string out_path = output_for(r, ".extxyz");
  const std::size_t n = t.disks();
  std::int32_t sizes = 0;
  for (std::int32_t s : t.species()) sizes = std::max(sizes, s + 1);
  const bool symbols = sizes <= static_cast<std::int32_t>(std::size(kElements));
  std::string text;
  for (std::int64_t k : picks) {
    const TrajectoryFrame f = t.frame(k);
    text += std::to_string(n) + "\n";
    text += "Lattice=\"" + num(f.box_edges[0]) + " 0 0 0 " + num(f.box_edges[1]) + " 0 0 0 1\" Origin=\"" +
            num(f.box_offset[0]) + " " + num(f.box_offset[1]) + " -0.5\" " +
            "Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:spin:R:1:id:I:1:tracer:I:1:type:I:1:mass:R:1 " +
            "Time=" + num(f.time) + " step=" + std::to_string(f.step) + " frame=" + std::to_string(k) +
            " pbc=\"F F F\"\n";
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t sp = t.species()[i];
      text += std::string(symbols ? kElements[sp] : "X") + " " + num(f.x[i]) + " " + num(f.z[i]) + " 0 " +
              num(t.radius()[i]) + " " + num(f.vx[i]) + " " + num(f.vz[i]) + " 0 " + num(f.omega[i]) + " " +
              std::to_string(f.id[i]) + " " + std::to_string(int(t.tracer()[i])) + " " + std::to_string(sp + 1) +
              " " + num(t.mass()[i]) + "\n";
    }
  }
  emit(out_path, text);
  if (out_path != "-")
    std::fprintf(stderr, "vibrodem: wrote %s (%zu frames, %zu disks; extended XYZ: open it in OVITO or ase.io.read)\n",
                 out_path.c_str(), picks.size(), n);
  return 0;
}

// LAMMPS text dump (OVITO, LAMMPS's own tools): vibrodem's (x, z, omega) are LAMMPS's
// (x, y, omegaz) as in the deck of `--format lammps-input`; id is vibrodem's id + 1.
int export_lammps_dump(const ExportRequest& r) {
  const H5mdTrajectory t(r.input);
  const std::vector<std::int64_t> picks = select_frames(r.frames, t.frames(), r.input);
  const std::string out_path = output_for(r, ".lammpstrj");
  const std::size_t n = t.disks();
  std::string text;
  for (std::int64_t k : picks) {
    const TrajectoryFrame f = t.frame(k);
    text += "ITEM: TIME\n" + num(f.time) + "\nITEM: TIMESTEP\n" + std::to_string(f.step) + "\n";
    text += "ITEM: NUMBER OF ATOMS\n" + std::to_string(n) + "\nITEM: BOX BOUNDS ff ff pp\n";
    text += num(f.box_offset[0]) + " " + num(f.box_offset[0] + f.box_edges[0]) + "\n" + num(f.box_offset[1]) +
            " " + num(f.box_offset[1] + f.box_edges[1]) + "\n-0.5 0.5\n";
    text += "ITEM: ATOMS id type x y z vx vy vz radius omegaz mass tracer\n";
    for (std::size_t i = 0; i < n; ++i) {
      text += std::to_string(f.id[i] + 1) + " " + std::to_string(t.species()[i] + 1) + " " + num(f.x[i]) + " " +
              num(f.z[i]) + " 0 " + num(f.vx[i]) + " " + num(f.vz[i]) + " 0 " + num(t.radius()[i]) + " " +
              num(f.omega[i]) + " " + num(t.mass()[i]) + " " + std::to_string(int(t.tracer()[i])) + "\n";
    }
  }
  emit(out_path, text);
  if (out_path != "-")
    std::fprintf(stderr, "vibrodem: wrote %s (%zu frames, %zu disks; a LAMMPS text dump: open it in OVITO)\n",
                 out_path.c_str(), picks.size(), n);
  return 0;
}

// The XDMF sidecar of a trajectory, rebuilt from the file (runs with output.xdmf = false, or
// a sidecar lost); by default FILE.xdmf beside it. Every frame: --frames does not apply.
int export_xdmf(const ExportRequest& r) {
  if (!r.frames.empty()) throw RequestError("--frames does not apply to --format xdmf (the sidecar names every frame)");
  const H5mdTrajectory t(r.input);
  const std::string out_path = r.output.empty() ? xdmf_sidecar_path(r.input) : r.output;
  if (std::filesystem::path(out_path).parent_path() != std::filesystem::path(r.input).parent_path())
    throw RequestError(out_path + ": the sidecar names " + r.input +
                       " by its file name, so it must be in the same folder");
  XdmfSidecar sidecar(r.input, t.disks(), out_path);
  sidecar.assign(t.headers());
  sidecar.write();
  std::fprintf(stderr, "vibrodem: wrote %s (%zu frames); open it in ParaView with the \"XDMF Reader\"\n",
               out_path.c_str(), sidecar.frames());
  return 0;
}

// LAMMPS input deck and data file of a scene's initial state (random pours are settled first).
int export_lammps_input(const ExportRequest& r) {
  if (r.output.empty()) throw RequestError("--format lammps-input needs -o DIR (the folder for the deck)");
  if (!r.frames.empty()) throw RequestError("--frames applies to trajectories, not to --format lammps-input");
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

// A new format is one more row.
const Format kFormats[] = {
    {"lammps-input", "a scene (TOML)", "DIR/in.vibrodem and DIR/data.vibrodem: the same bed in LAMMPS",
     export_lammps_input},
    {"extxyz", "an H5MD trajectory", "extended XYZ for OVITO and ASE (default OUT: TRAJ.extxyz)", export_extxyz},
    {"lammps-dump", "an H5MD trajectory", "a LAMMPS text dump for OVITO (default OUT: TRAJ.lammpstrj)",
     export_lammps_dump},
    {"xdmf", "an H5MD trajectory", "its XDMF sidecar for ParaView, rebuilt (default OUT: TRAJ.xdmf)", export_xdmf},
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
  // The input's problems (missing, not HDF5, ...) are named by the format's reader, exit 2.
  export_->add_option("input", input_, "Scene file (TOML) or trajectory (H5MD), as the format needs")->required();
  export_->add_option("--format", format_, "Output format")->required()->check(CLI::IsMember(names));
  export_->add_option("-o,--output", output_,
                      "Output: a directory for lammps-input, a file (or - for stdout) for the others");
  export_->add_option("--frames", frames_, "Trajectory formats: frames A:B:S as a python slice (default: all)");
  export_->add_option("--set", sets_, "Override a scene key: KEY=VALUE")->allow_extra_args(false);
  export_->add_option("--threads", threads_, "Threads for settling a random pour")->check(CLI::Range(1, 256));
  export_->add_option("--dump-every", dump_every_,
                      "lammps-input: steps between dump frames (default: measure.phases_per_period per period)")
      ->check(CLI::PositiveNumber);
}

bool ExportCommands::selected() const { return export_->parsed(); }

int ExportCommands::run() const {
  const ExportRequest request{input_, output_, sets_, threads_, dump_every_, frames_};
  try {
    for (const Format& f : kFormats)
      if (format_ == f.name) return f.write(request);
    std::fprintf(stderr, "vibrodem: error: unknown format %s\n", format_.c_str());
    return 2;
  } catch (const SceneError& e) {
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    return 2;
  } catch (const RequestError& e) {
    std::fprintf(stderr, "vibrodem: error: cannot export: %s\n", e.what());
    return 2;
  } catch (const TrajectoryError& e) {
    std::fprintf(stderr, "vibrodem: error: cannot export: %s\n", e.what());
    return 2;
  } catch (const io::OutputPathError& e) {
    std::fprintf(stderr, "vibrodem: error: cannot export: %s\n", e.what());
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

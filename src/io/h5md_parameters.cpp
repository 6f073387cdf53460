// /h5md and /parameters of an H5MD trajectory (src/io/h5md_parameters.hpp).
#include "h5md_parameters.hpp"

#include <cstdint>
#include <stdexcept>
#include <utility>

#include "vibrodem/scene_names.hpp"

#ifndef VIBRODEM_VERSION
#define VIBRODEM_VERSION "0.1.0"
#endif

namespace vibrodem::hdf5 {
namespace {

void write_h5md_group(const SeriesFile& f, const std::string& author_name) {
  Hid h5md = f.make_group(f.file.get(), "h5md", "/h5md");
  const int version[2] = {1, 1};
  f.attr_numeric(h5md.get(), "version", H5T_STD_I32LE, H5T_NATIVE_INT, version, 2, true, "/h5md");
  Hid author = f.make_group(h5md.get(), "author", "/h5md/author");
  f.attr_string(author.get(), "name", author_name, "/h5md/author");
  Hid creator = f.make_group(h5md.get(), "creator", "/h5md/creator");
  f.attr_string(creator.get(), "name", "vibrodem", "/h5md/creator");
  f.attr_string(creator.get(), "version", VIBRODEM_VERSION, "/h5md/creator");
}

// /parameters/vibrodem: the scene's numbers as attributes.
void write_scene_attributes(const SeriesFile& f, hid_t params, const Scene& scene, std::size_t n) {
  const std::string pv = "/parameters/vibrodem";
  Hid vib = f.make_group(params, "vibrodem", pv);
  const hid_t g = vib.get();
  f.attr_double(g, "gravity", scene.gravity, pv);
  f.attr_double(g, "box_width", scene.box.width, pv);
  f.attr_double(g, "box_height", scene.box.height, pv);
  f.attr_double(g, "drive_amplitude", scene.drive.amplitude, pv);
  f.attr_double(g, "drive_gamma", scene.drive.gamma, pv);
  f.attr_double(g, "drive_omega", scene.drive.omega, pv);
  f.attr_double(g, "drive_phase", scene.drive.phase, pv);
  f.attr_double(g, "drive_ramp_periods", scene.drive.ramp_periods, pv);
  f.attr_int64(g, "drive_move_side_walls", scene.drive.move_side_walls ? 1 : 0, pv);
  const std::pair<const char*, const ContactParams*> contacts[] = {{"", &scene.contact},
                                                                    {"wall_", &scene.wall}};
  for (const auto& [prefix, c] : contacts) {
    const std::string p = prefix;
    f.attr_double(g, p + "k_n", c->k_n, pv);
    f.attr_double(g, p + "k_t", c->k_t, pv);
    f.attr_double(g, p + "gamma_n", c->gamma_n, pv);
    f.attr_double(g, p + "gamma_t", c->gamma_t, pv);
    f.attr_double(g, p + "mu", c->mu, pv);
    f.attr_int64(g, p + "clamp_normal", c->clamp_normal ? 1 : 0, pv);
  }
  f.attr_int64(g, "count", scene.particles.count, pv);
  f.attr_int64(g, "disks", static_cast<std::int64_t>(n), pv);
  f.attr_double(g, "diameter", scene.particles.diameter, pv);
  f.attr_double(g, "density", scene.particles.density, pv);
  f.attr_string(g, "init", init_name(scene.particles.init).file, pv);
  const std::uint64_t seed = scene.particles.seed;
  f.attr_numeric(g, "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, &seed, 1, false, pv);
  f.attr_double(g, "jitter", scene.particles.jitter, pv);
  f.attr_string(g, "size_distribution", size_distribution_name(scene.particles.size_distribution),
                pv);
  f.attr_double(g, "polydispersity", scene.particles.polydispersity, pv);
}

}  // namespace

std::string overrides_text(const Scene& scene) {
  std::string overrides;
  for (const auto& [key, value] : scene.overrides) {
    if (!overrides.empty()) overrides += '\n';
    overrides += key + "=" + value;
  }
  return overrides;
}

void write_h5md_parameters(const SeriesFile& f, const Scene& scene, std::size_t n, const std::string& author) {
  write_h5md_group(f, author);
  Hid params = f.make_group(f.file.get(), "parameters", "/parameters");
  f.string_dataset(params.get(), "scene", scene.text, "/parameters");
  f.string_dataset(params.get(), "overrides", overrides_text(scene), "/parameters");
  f.string_dataset(params.get(), "source", scene.source, "/parameters");
  write_scene_attributes(f, params.get(), scene, n);
}

void check_h5md_parameters(const SeriesFile& f, const Scene& scene) {
  Hid params = f.open_group(f.file.get(), "parameters", "/parameters");
  if (f.read_string(params.get(), "scene", "/parameters/scene") != scene.text ||
      f.read_string(params.get(), "overrides", "/parameters/overrides") != overrides_text(scene))
    throw std::runtime_error(f.path + ": cannot continue this file: its /parameters/scene or "
                             "/parameters/overrides is not the checkpoint's run (give another --output)");
}

}  // namespace vibrodem::hdf5

// Scene loading: the entry points (load_scene, parse_scene, validate_scene) that chain the parts
// of src/scene/: TOML, the built-in defaults, --set overrides, reader, validation.
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "../toml_support.hpp"
#include "scene_internal.hpp"
#include "vibrodem/io/output_path.hpp"

namespace vibrodem {

using scene_detail::Locator;

namespace {

// Issue 13: an empty (or truncated to nothing) scene file is refused, never run on defaults.
void refuse_empty(const std::string& text, const std::string& path) {
  try {
    if (toml::parse(text, path).empty())
      throw SceneError(path + ": the scene file sets no key (empty, or only comments); refusing to run on "
                       "defaults alone (copy examples/default.toml and edit it)");
  } catch (const toml::parse_error&) {
    // parse_scene reports syntax errors with their line
  }
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& source,
                  const std::vector<std::string>& overrides) {
  toml::table root = parse_toml<SceneError>(source, [&] { return toml::parse(text, source); });
  Scene scene;
  scene.source = source;
  scene.text = text;
  scene.overrides = scene_detail::split_overrides(overrides);
  std::vector<std::string> defaulted = scene_detail::merge_defaults(root, scene.overrides);  // issue 13
  const Locator where(source, &root, scene.overrides, std::move(defaulted));
  scene_detail::apply_overrides(root, scene.overrides, where);
  scene_detail::read_scene(root, where, scene);
  scene_detail::check_scene(scene, where);
  return scene;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  // Issue 13: say why a file cannot be read (missing, symlink loop, a folder, permission).
  if (const std::string problem = io::input_problem(path); !problem.empty())
    throw SceneError(path + ": cannot open scene file: " + problem);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path + ": cannot open scene file: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SceneError(path + ": cannot read scene file: " + std::strerror(errno));
  refuse_empty(text.str(), path);
  return parse_scene(text.str(), path, overrides);
}

void validate_scene(const Scene& scene) {
  // Re-parse the stored text, when there is one, so messages can name lines.
  toml::table root;
  bool have_root = false;
  if (!scene.text.empty()) {
    try {
      root = toml::parse(scene.text, scene.source);
      have_root = true;
    } catch (const toml::parse_error&) {
      have_root = false;
    }
  }
  const Locator where(scene.source.empty() ? "<scene>" : scene.source, have_root ? &root : nullptr,
                      scene.overrides);
  scene_detail::check_scene(scene, where);
}

}  // namespace vibrodem

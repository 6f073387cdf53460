// Scene loading: the entry points (load_scene, parse_scene, validate_scene) that chain the parts
// of src/scene/: TOML, --set overrides, reader, validation.
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "../toml_support.hpp"
#include "scene_internal.hpp"

namespace vibrodem {

using scene_detail::Locator;

Scene parse_scene(const std::string& text, const std::string& source,
                  const std::vector<std::string>& overrides) {
  toml::table root = parse_toml<SceneError>(source, [&] { return toml::parse(text, source); });
  Scene scene;
  scene.source = source;
  scene.text = text;
  scene.overrides = scene_detail::split_overrides(overrides);
  const Locator where(source, &root, scene.overrides);
  scene_detail::apply_overrides(root, scene.overrides, where);
  scene_detail::read_scene(root, where, scene);
  scene_detail::check_scene(scene, where);
  return scene;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path + ": cannot open scene file: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SceneError(path + ": cannot read scene file: " + std::strerror(errno));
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

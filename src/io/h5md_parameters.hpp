// The H5MD file's description of its run: /h5md (version, author, creator) and /parameters
// (the scene text, overrides and source, and the scene's numbers as attributes of vibrodem/).
#pragma once

#include <cstddef>
#include <string>

#include "h5_series_file.hpp"
#include "vibrodem/scene.hpp"

namespace vibrodem::hdf5 {

// The scene's --set overrides as /parameters/overrides stores them: "key=value" lines.
std::string overrides_text(const Scene& scene);
// Writes /h5md and /parameters of a new file for n disks.
void write_h5md_parameters(const SeriesFile& f, const Scene& scene, std::size_t n, const std::string& author);
// Refuses (std::runtime_error) to continue a file whose /parameters are another run's.
void check_h5md_parameters(const SeriesFile& f, const Scene& scene);

}  // namespace vibrodem::hdf5

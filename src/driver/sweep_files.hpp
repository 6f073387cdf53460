// Files of a sweep's output directory: whole-file reads and atomic writes, JSON that may be
// missing or torn, the finished test of a point, and the host's core count.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "vibrodem/driver/sweep.hpp"

namespace vibrodem::driver {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::string read_text(const fs::path& path);
// Writes path + ".tmp", then renames it over path (io::write_text_atomically). Issue 13:
// never renamed over a device, FIFO or folder; a write error names the file and cause.
void write_atomically(const fs::path& path, const std::string& text);
// The sweep's output folder: created with its parents; refused (SweepError, exit 2) when a
// part of it is not a folder or it cannot be written.
void create_sweep_folder(const fs::path& out);
// The last `lines` lines of a text file (at most 4 kB).
std::string tail(const fs::path& path, int lines);
// The file's JSON, or null when it is missing or does not parse.
Json parse_json_file(const fs::path& path);
// A point in directory dir is finished: summary.json says "completed": true and point.json
// records the same base and overrides.
bool finished(const Sweep& sweep, const SweepPoint& p, const fs::path& dir);
// CPUs this process may run on.
int core_count();

}  // namespace vibrodem::driver

// Files of a sweep's output directory (src/driver/sweep_files.hpp).
#include "sweep_files.hpp"

#include "vibrodem/io/output_path.hpp"

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace vibrodem::driver {

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_atomically(const fs::path& path, const std::string& text) {
  io::write_text_atomically(path.string(), text);
}

void create_sweep_folder(const fs::path& out) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw SweepError(out.string() + ": cannot create the sweep folder: " + ec.message());
  if (!fs::is_directory(out)) throw SweepError(out.string() + ": the sweep output is not a folder");
  try {
    io::check_output_path((out / "points.json").string(), "sweep output");
  } catch (const io::OutputPathError& e) {
    throw SweepError(e.what());
  }
}

std::string tail(const fs::path& path, int lines) {
  std::string text = read_text(path);
  if (text.size() > 4096) text = text.substr(text.size() - 4096);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  std::size_t pos = text.size();
  for (int i = 0; i < lines && pos != std::string::npos && pos > 0; ++i) pos = text.rfind('\n', pos - 1);
  return pos == std::string::npos || pos == 0 ? text : text.substr(pos + 1);
}

Json parse_json_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return Json();
  try {
    return Json::parse(read_text(path));
  } catch (const Json::exception&) {
    return Json();
  }
}

bool finished(const Sweep& sweep, const SweepPoint& p, const fs::path& dir) {
  const Json summary = parse_json_file(dir / "summary.json");
  if (!summary.is_object() || summary.value("completed", false) != true) return false;
  const Json stored = parse_json_file(dir / "point.json");
  const Json want = sweep_point_record(sweep, p);
  return stored.is_object() && stored.value("base", "") == want["base"] &&
         stored.value("overrides", Json()) == want["overrides"];
}

std::string quote_toml(const std::string& s) {
  if (s.find_first_of("'\n\r") == std::string::npos) return "'" + s + "'";
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    if (c == '\r') {
      out += "\\r";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

int core_count() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
}

}  // namespace vibrodem::driver

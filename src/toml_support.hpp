// TOML parsing with one message for a syntax error, shared by scene and sweep files.
#pragma once

#include <toml++/toml.h>

#include <string>

namespace vibrodem {

// Runs parse() (toml::parse or toml::parse_file); a syntax error becomes
// Error("SOURCE:LINE:COLUMN: TOML syntax error: DESCRIPTION").
template <class Error, class Parse>
toml::table parse_toml(const std::string& source, Parse&& parse) {
  try {
    return parse();
  } catch (const toml::parse_error& e) {
    const auto& at = e.source().begin;
    throw Error(source + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                ": TOML syntax error: " + std::string(e.description()));
  }
}

}  // namespace vibrodem

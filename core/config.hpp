#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

namespace strata {

// Parses a TOML file; a syntax error becomes an Error naming the file, line and column.
toml::table load_toml(const std::filesystem::path& file);

// Applies one `--set key=value` assignment: the key is dotted (tables are created as needed, and a
// string met on the way, such as `sorter = "cpu"`, becomes the table `{ name = "cpu" }`); the value is
// read as a TOML value (numbers, booleans, arrays, inline tables), a bare word as a string.
void apply_override(toml::table& root, const std::string& assignment);

// Throws Error unless every key of `table` is in `valid`, naming `where` and listing the valid keys.
void check_keys(const toml::table& table, const std::string& where, const std::vector<std::string>& valid);

nlohmann::json toml_to_json(const toml::node& node);

}  // namespace strata

#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

namespace strata {

using ParamValue = std::variant<bool, int64_t, double, std::string>;

// One parameter a module accepts, with its default; `strata list` prints these.
struct ParamSpec {
  std::string name;
  ParamValue default_value;
  std::string help;
  std::vector<std::string> choices;  // allowed strings; empty: any
  std::optional<double> min = std::nullopt, max = std::nullopt;  // allowed numeric range, inclusive
};

std::string to_string(const ParamValue& v);
nlohmann::json to_json(const ParamValue& v);
std::string type_name(const ParamValue& v);

// A module's parameters resolved against its specs: given values checked for name, type and range,
// every missing one filled with its default.
class ModuleParams {
 public:
  ModuleParams() = default;
  // `where` names the config table for messages, e.g. "render.sorter (bitonic)".
  ModuleParams(const std::string& where, const std::vector<ParamSpec>& specs, const toml::table& given);

  bool flag(const std::string& name) const { return std::get<bool>(get(name)); }
  int64_t integer(const std::string& name) const { return std::get<int64_t>(get(name)); }
  double real(const std::string& name) const { return std::get<double>(get(name)); }
  const std::string& text(const std::string& name) const { return std::get<std::string>(get(name)); }

  const std::vector<std::pair<std::string, ParamValue>>& values() const { return values_; }
  nlohmann::json to_json() const;

 private:
  const ParamValue& get(const std::string& name) const;
  std::vector<std::pair<std::string, ParamValue>> values_;
};

}  // namespace strata

#include "core/module_params.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace strata {

std::string to_string(const ParamValue& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, bool>) return x ? "true" : "false";
        else if constexpr (std::is_same_v<T, std::string>) return "\"" + x + "\"";
        else if constexpr (std::is_same_v<T, double>) {
          std::ostringstream s;
          s << x;
          return s.str();
        } else
          return std::to_string(x);
      },
      v);
}

nlohmann::json to_json(const ParamValue& v) {
  return std::visit([](const auto& x) { return nlohmann::json(x); }, v);
}

std::string type_name(const ParamValue& v) {
  static const char* names[] = {"boolean", "integer", "number", "string"};
  return names[v.index()];
}

namespace {

// Reads a TOML node as the type of `like`; integers are accepted where a number is expected.
std::optional<ParamValue> convert(const toml::node& node, const ParamValue& like) {
  switch (like.index()) {
    case 0:
      if (auto b = node.value_exact<bool>()) return *b;
      break;
    case 1:
      if (auto i = node.value_exact<int64_t>()) return *i;
      break;
    case 2:
      if (auto d = node.value_exact<double>()) return *d;
      if (auto i = node.value_exact<int64_t>()) return static_cast<double>(*i);
      break;
    case 3:
      if (auto s = node.value_exact<std::string>()) return *s;
      break;
  }
  return std::nullopt;
}

}  // namespace

ModuleParams::ModuleParams(const std::string& where, const std::vector<ParamSpec>& specs, const toml::table& given) {
  for (const auto& [key, node] : given) {
    const std::string k(key.str());
    if (k == "name") continue;
    bool known = false;
    for (const auto& s : specs) known |= s.name == k;
    if (!known) {
      std::string valid;
      for (const auto& s : specs) valid += (valid.empty() ? "" : ", ") + s.name;
      throw Error(where + ": unknown parameter '" + k + "' (valid: " + (valid.empty() ? "none" : valid) + ")");
    }
  }
  for (const auto& spec : specs) {
    ParamValue value = spec.default_value;
    if (const toml::node* node = given.get(spec.name)) {
      auto v = convert(*node, spec.default_value);
      if (!v) throw Error(where + ": parameter '" + spec.name + "' must be a " + type_name(spec.default_value));
      value = *v;
    }
    if (!spec.choices.empty()) {
      const auto& s = std::get<std::string>(value);
      bool ok = false;
      std::string list;
      for (const auto& c : spec.choices) {
        ok |= c == s;
        list += (list.empty() ? "" : ", ") + c;
      }
      if (!ok) throw Error(where + ": parameter '" + spec.name + "' is \"" + s + "\"; valid: " + list);
    }
    if (value.index() == 1 || value.index() == 2) {
      const double x = value.index() == 1 ? static_cast<double>(std::get<int64_t>(value)) : std::get<double>(value);
      if (!std::isfinite(x) || (spec.min && x < *spec.min) || (spec.max && x > *spec.max)) {
        std::ostringstream msg;
        msg << where << ": parameter '" << spec.name << "' = " << to_string(value) << " is out of range";
        if (spec.min) msg << " (min " << *spec.min << ")";
        if (spec.max) msg << " (max " << *spec.max << ")";
        throw Error(msg.str());
      }
    }
    values_.emplace_back(spec.name, value);
  }
}

const ParamValue& ModuleParams::get(const std::string& name) const {
  for (const auto& [k, v] : values_)
    if (k == name) return v;
  throw Error("internal: module has no parameter '" + name + "'");
}

nlohmann::json ModuleParams::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : values_) j[k] = strata::to_json(v);
  return j;
}

}  // namespace strata

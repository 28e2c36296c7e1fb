#include "core/config.hpp"

#include <sstream>

#include "core/error.hpp"

namespace strata {

toml::table load_toml(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw Error(file.string() + ": no such file");
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << file.string() << ":" << e.source().begin.line << ":" << e.source().begin.column << ": " << e.description();
    throw Error(msg.str());
  }
}

namespace {

toml::node_view<toml::node> parse_value(const std::string& text, toml::table& holder) {
  try {
    holder = toml::parse("v = " + text);
    return holder["v"];
  } catch (const toml::parse_error&) {
    holder = toml::table{{"v", text}};
    return holder["v"];
  }
}

}  // namespace

void apply_override(toml::table& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw Error("--set " + assignment + ": expected key=value, e.g. --set image.width=1024");
  const std::string key = assignment.substr(0, eq);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw Error("--set " + assignment + ": empty component in key '" + key + "'");
    parts.push_back(p);
  }
  toml::table holder;
  toml::node_view<toml::node> value = parse_value(assignment.substr(eq + 1), holder);
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (n && n->is_string()) {
      const std::string name = n->value<std::string>().value();
      t->insert_or_assign(parts[i], toml::table{{"name", name}});
      n = t->get(parts[i]);
    }
    if (!n) {
      t->insert_or_assign(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table())
      throw Error("--set " + assignment + ": '" + parts[i] + "' holds a value, not a table");
    t = n->as_table();
  }
  t->insert_or_assign(parts.back(), *value.node());
}

void check_keys(const toml::table& table, const std::string& where, const std::vector<std::string>& valid) {
  for (const auto& [k, v] : table) {
    const std::string key(k.str());
    bool ok = false;
    for (const auto& name : valid) ok |= name == key;
    if (!ok) {
      std::string list;
      for (const auto& name : valid) list += (list.empty() ? "" : ", ") + name;
      throw Error("unknown key '" + key + "' in " + where + " (valid: " + list + ")");
    }
  }
}

nlohmann::json toml_to_json(const toml::node& node) {
  if (const auto* t = node.as_table()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [k, v] : *t) j[std::string(k.str())] = toml_to_json(v);
    return j;
  }
  if (const auto* a = node.as_array()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& v : *a) j.push_back(toml_to_json(v));
    return j;
  }
  if (auto v = node.value_exact<std::string>()) return *v;
  if (auto v = node.value_exact<int64_t>()) return *v;
  if (auto v = node.value_exact<double>()) return *v;
  if (auto v = node.value_exact<bool>()) return *v;
  // Dates and times: kept in their TOML spelling.
  std::ostringstream s;
  node.visit([&](const auto& v) { s << v; });
  return s.str();
}

}  // namespace strata

// One schema per config (the table's in engine/table.cpp, training's and the league's in
// rl/config/): every key's name, type, accepted values, unit and meaning, bound to its
// field. Parsing with its errors (unknown keys, wrong types, values out of range), the JSON
// a config is written as, and the reference tables of `foos config --reference` that
// docs/ carries all come from it; what relates several keys stays in each config's
// validate().
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace foos {

// One key. `read` is empty for a key its config's parser handles itself (a preset, a
// nested config, a derived key): the schema documents it and leaves it alone.
template <class C>
struct ConfigKey {
  std::string name;    // dotted inside sections: "geometry.field_length"
  std::string type;    // as errors say it: "a number", "an integer", "a string", ...
  std::string values;  // what the reference lists as accepted: "[0.3, 5]", "striker, game"
  std::string unit;    // "m", "1/s", "-"; empty for keys without one
  std::string doc;
  // Reads a JSON value into the config: "" when accepted, else what is wrong, as a clause
  // after the key's name ("must be a number, got \"high\""); a clause that starts with '['
  // names an element ("[1] is ...").
  std::function<std::string(const nlohmann::json&, C&)> read;
  std::function<nlohmann::json(const C&)> write;
};

// The shortest decimal that reads back as the same float (0.024, not 0.024000000208616257).
inline double shortest_decimal(float v) {
  return std::strtod(fmt::format("{}", v).c_str(), nullptr);
}

template <class C>
class ConfigSchema {
 public:
  using json = nlohmann::json;
  // A field of the config. Writing reads it through the same accessor (a const_cast: the
  // accessors only select a member).
  template <class V>
  using Field = std::function<V&(C&)>;

  // The member `m` of the config: a field for the adders below.
  template <class V>
  static Field<V> member(V C::*m) {
    return [m](C& c) -> V& { return c.*m; };
  }

  ConfigSchema& add(ConfigKey<C> k) {
    keys_.push_back(std::move(k));
    return *this;
  }

  // A number in [min, max] (float or double fields; unit for the reference).
  template <class F>
  ConfigSchema& number(std::string name, Field<F> f, double min, double max, std::string unit,
                       std::string doc) {
    static_assert(std::is_floating_point_v<F>);
    const bool any = min <= -1e30 && max >= 1e30;
    return add({std::move(name), "a number", any ? "any" : fmt::format("[{}, {}]", min, max),
                std::move(unit), std::move(doc),
                [f, min, max](const json& v, C& c) -> std::string {
                  if (!v.is_number()) return "must be a number, got " + v.dump();
                  const double d = v.get<double>();
                  if (!std::isfinite(d) || d < min || d > max)
                    return fmt::format("must be in [{}, {}], got {}", min, max, v.dump());
                  f(c) = F(d);
                  return "";
                },
                [f](const C& c) -> json {
                  const F v = f(const_cast<C&>(c));
                  if constexpr (std::is_same_v<F, float>) return shortest_decimal(v);
                  return v;
                }});
  }
  template <class F>
  ConfigSchema& number(std::string name, F C::*m, double min, double max, std::string unit,
                       std::string doc) {
    return number<F>(std::move(name), member(m), min, max, std::move(unit), std::move(doc));
  }

  // An integer in [min, max] (int, int64_t or uint64_t fields).
  template <class I>
  ConfigSchema& integer(std::string name, Field<I> f, double min, double max, std::string doc,
                        std::string unit = "") {
    static_assert(std::is_integral_v<I>);
    const std::string values =
        max >= 1e18 ? fmt::format(">= {}", min) : fmt::format("[{}, {}]", min, max);
    return add({std::move(name), "an integer", values, std::move(unit), std::move(doc),
                [f, min, max](const json& v, C& c) -> std::string {
                  const bool ok =
                      std::is_unsigned_v<I> ? v.is_number_unsigned() : v.is_number_integer();
                  if (!ok)
                    return fmt::format("must be {}, got {}",
                                       std::is_unsigned_v<I> ? "an unsigned integer" : "an integer",
                                       v.dump());
                  const double d = v.get<double>();
                  if (d < min || d > max)
                    return max >= 1e18
                               ? fmt::format("must be >= {}, got {}", min, v.dump())
                               : fmt::format("must be in [{}, {}], got {}", min, max, v.dump());
                  f(c) = v.get<I>();
                  return "";
                },
                [f](const C& c) -> json { return f(const_cast<C&>(c)); }});
  }
  template <class I>
  ConfigSchema& integer(std::string name, I C::*m, double min, double max, std::string doc,
                        std::string unit = "") {
    return integer<I>(std::move(name), member(m), min, max, std::move(doc), std::move(unit));
  }

  ConfigSchema& boolean(std::string name, Field<bool> f, std::string doc) {
    return add({std::move(name), "a boolean", "true, false", "", std::move(doc),
                [f](const json& v, C& c) -> std::string {
                  if (!v.is_boolean()) return "must be true or false, got " + v.dump();
                  f(c) = v.get<bool>();
                  return "";
                },
                [f](const C& c) -> json { return f(const_cast<C&>(c)); }});
  }
  ConfigSchema& boolean(std::string name, bool C::*m, std::string doc) {
    return boolean(std::move(name), member(m), std::move(doc));
  }

  // A string; `choices` empty: any string.
  ConfigSchema& text(std::string name, Field<std::string> f, std::vector<std::string> choices,
                     std::string doc) {
    return add({std::move(name), "a string", joined(choices), "", std::move(doc),
                [f, choices](const json& v, C& c) -> std::string {
                  if (!v.is_string()) return "must be a string, got " + v.dump();
                  const std::string s = v.get<std::string>();
                  if (!choices.empty() && !contains(choices, s))
                    return fmt::format("must be one of {}, got {}", joined(choices), v.dump());
                  f(c) = s;
                  return "";
                },
                [f](const C& c) -> json { return f(const_cast<C&>(c)); }});
  }
  ConfigSchema& text(std::string name, std::string C::*m, std::vector<std::string> choices,
                     std::string doc) {
    return text(std::move(name), member(m), std::move(choices), std::move(doc));
  }

  // An enum written by name: names[i] is the value E(i).
  template <class E>
  ConfigSchema& enumeration(std::string name, Field<E> f, std::vector<std::string> names,
                            std::string doc) {
    return add({std::move(name), "a string", joined(names), "", std::move(doc),
                [f, names](const json& v, C& c) -> std::string {
                  for (size_t i = 0; i < names.size() && v.is_string(); ++i)
                    if (v.get<std::string>() == names[i]) {
                      f(c) = E(i);
                      return "";
                    }
                  return fmt::format("must be one of {}, got {}", joined(names), v.dump());
                },
                [f, names](const C& c) -> json { return names[size_t(f(const_cast<C&>(c)))]; }});
  }
  template <class E>
  ConfigSchema& enumeration(std::string name, E C::*m, std::vector<std::string> names,
                            std::string doc) {
    return enumeration<E>(std::move(name), member(m), std::move(names), std::move(doc));
  }

  // A list of numbers (float) or of integers in [min, max] (int).
  template <class V>
  ConfigSchema& list(std::string name, Field<std::vector<V>> f, double min, double max,
                     std::string unit, std::string doc) {
    constexpr bool ints = std::is_integral_v<V>;
    const bool any = min <= -1e30 && max >= 1e30;
    return add(
        {std::move(name), ints ? "an array of integers" : "an array of numbers",
         any ? "any" : fmt::format("each in [{}, {}]", min, max), std::move(unit), std::move(doc),
         [f, min, max](const json& v, C& c) -> std::string {
           if (!v.is_array())
             return fmt::format("must be {}, got {}",
                                ints ? "an array of integers" : "an array of numbers", v.dump());
           std::vector<V> out;
           for (size_t i = 0; i < v.size(); ++i) {
             const json& e = v[i];
             if (ints ? !e.is_number_integer() : !e.is_number())
               return fmt::format("[{}] must be {}, got {}", i, ints ? "an integer" : "a number",
                                  e.dump());
             const double d = e.get<double>();
             if (!std::isfinite(d) || d < min || d > max)
               return fmt::format("[{}] must be in [{}, {}], got {}", i, min, max, e.dump());
             out.push_back(V(d));
           }
           f(c) = std::move(out);
           return "";
         },
         [f](const C& c) -> json {
           json a = json::array();
           for (V x : f(const_cast<C&>(c))) {
             if constexpr (std::is_same_v<V, float>)
               a.push_back(shortest_decimal(x));
             else
               a.push_back(x);
           }
           return a;
         }});
  }
  template <class V>
  ConfigSchema& list(std::string name, std::vector<V> C::*m, double min, double max,
                     std::string unit, std::string doc) {
    return list<V>(std::move(name), member(m), min, max, std::move(unit), std::move(doc));
  }

  // Every key of `sub` under `prefix` ("rods.striker." or "" for none), on the part of
  // this config that `part` selects.
  template <class S, class Part>
  ConfigSchema& nest(const std::string& prefix, const ConfigSchema<S>& sub, Part select) {
    const std::function<S&(C&)> part = select;
    for (const ConfigKey<S>& k : sub.keys()) {
      ConfigKey<C> n{prefix + k.name, k.type, k.values, k.unit, k.doc, nullptr, nullptr};
      if (k.read) n.read = [r = k.read, part](const json& v, C& c) { return r(v, part(c)); };
      if (k.write) n.write = [w = k.write, part](const C& c) { return w(part(const_cast<C&>(c))); };
      keys_.push_back(std::move(n));
    }
    return *this;
  }

  // A key the config's parser reads itself (preset, a nested config): documented only.
  ConfigSchema& handled(std::string name, std::string type, std::string values, std::string doc) {
    return add({std::move(name), std::move(type), std::move(values), "", std::move(doc), nullptr,
                nullptr});
  }

  // An old name still read as `name`, with a one-line notice on stderr.
  ConfigSchema& renamed(std::string old_name, std::string name) {
    renamed_[std::move(old_name)] = std::move(name);
    return *this;
  }
  // Words added to the unknown-key error of a likely mistake ("n_steps").
  ConfigSchema& hint(std::string wrong, std::string words) {
    hints_[std::move(wrong)] = std::move(words);
    return *this;
  }

  const std::vector<ConfigKey<C>>& keys() const { return keys_; }
  const ConfigKey<C>* find(const std::string& name) const {
    for (const ConfigKey<C>& k : keys_)
      if (k.name == name) return &k;
    return nullptr;
  }

  // Reads every key of the JSON object `j` into `c` (sections are nested objects). Keys the
  // parser handles itself are skipped. Throws E naming `source` and the key: an unknown key
  // (with the known ones), a wrong type or a value out of range.
  template <class E>
  void read(const json& j, C& c, const std::string& source) const {
    if (!j.is_object()) throw E(fmt::format("{}: the config must be a JSON object", source));
    read_object<E>(j, c, source, "");
  }

  // Every key with a value, nested by section.
  json write(const C& c) const {
    json j = json::object();
    for (const ConfigKey<C>& k : keys_) {
      if (!k.write) continue;
      json* at = &j;
      size_t start = 0;
      for (size_t dot; (dot = k.name.find('.', start)) != std::string::npos; start = dot + 1)
        at = &(*at)[k.name.substr(start, dot - start)];
      (*at)[k.name.substr(start)] = k.write(c);
    }
    return j;
  }

  // The markdown reference: | key | one column per (title, config) | unit | values |
  // meaning |, the unit column only when a key has one.
  std::string reference(const std::vector<std::pair<std::string, C>>& columns) const {
    bool units = false;
    for (const ConfigKey<C>& k : keys_) units |= !k.unit.empty();
    std::string head = "| key |", rule = "|---|";
    for (const auto& col : columns) head += " " + col.first + " |", rule += "---|";
    if (units) head += " unit |", rule += "---|";
    std::string o = head + " values | meaning |\n" + rule + "---|---|\n";
    for (const ConfigKey<C>& k : keys_) {
      o += "| `" + k.name + "` |";
      for (const auto& col : columns)
        o += k.write ? " `" + k.write(col.second).dump() + "` |" : " |";
      if (units) o += " " + k.unit + " |";
      o += " " + k.values + " | " + k.doc + " |\n";
    }
    return o;
  }

 private:
  static bool contains(const std::vector<std::string>& v, const std::string& s) {
    for (const std::string& x : v)
      if (x == s) return true;
    return false;
  }
  static std::string joined(const std::vector<std::string>& v) {
    std::string r;
    for (const std::string& x : v) r += (r.empty() ? "" : ", ") + x;
    return r;
  }
  // The names right under `prefix` (keys and sections), in the schema's order.
  std::vector<std::string> names_under(const std::string& prefix) const {
    std::vector<std::string> out;
    for (const ConfigKey<C>& k : keys_) {
      if (k.name.compare(0, prefix.size(), prefix) != 0) continue;
      const std::string rest = k.name.substr(prefix.size());
      const std::string first = rest.substr(0, rest.find('.'));
      if (!contains(out, first)) out.push_back(first);
    }
    return out;
  }

  template <class E>
  void read_object(const json& j, C& c, const std::string& source,
                   const std::string& section) const {
    const std::string prefix = section.empty() ? "" : section + ".";
    for (const auto& [name_in_file, v] : j.items()) {
      const std::string given = prefix + name_in_file;
      std::string name = given;
      if (auto r = renamed_.find(given); r != renamed_.end()) {
        name = r->second;
        std::fprintf(stderr, "foos: %s: key '%s' is now '%s'; read as '%s'\n", source.c_str(),
                     given.c_str(), name.c_str(), name.c_str());
      }
      if (const ConfigKey<C>* k = find(name)) {
        if (!k->read) continue;  // the parser's own key
        const std::string why = k->read(v, c);
        if (why.empty()) continue;
        std::string key = given, clause = why;
        if (why[0] == '[') {  // an element: "[1] must be ..." names observation.channels[1]
          const size_t close = why.find(']');
          key += why.substr(0, close + 1);
          clause = why.substr(close + 2);
        }
        throw E(fmt::format("{}: key '{}' {}", source, key, clause));
      }
      if (!names_under(name + ".").empty()) {
        if (!v.is_object())
          throw E(fmt::format("{}: key '{}' must be an object of the keys {}, got {}", source,
                              given, joined(names_under(name + ".")), v.dump()));
        read_object<E>(v, c, source, name);
        continue;
      }
      const auto h = hints_.find(given);
      throw E(fmt::format("{}: unknown key '{}'{}; known keys{}: {}", source, given,
                          h == hints_.end() ? "" : " (" + h->second + ")",
                          section.empty() ? "" : " in '" + section + "'",
                          joined(names_under(prefix))));
    }
  }

  std::vector<ConfigKey<C>> keys_;
  std::map<std::string, std::string> renamed_, hints_;
};

}  // namespace foos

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
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace foos {

// The numbers a key accepts: [lo, hi], either end open or unbounded; always finite.
struct Range {
  double lo = -HUGE_VAL, hi = HUGE_VAL;
  bool lo_open = false, hi_open = false;

  static Range any() { return {}; }
  static Range in(double lo, double hi) { return {lo, hi, false, false}; }        // [lo, hi]
  static Range above(double lo) { return {lo, HUGE_VAL, true, false}; }           // > lo
  static Range at_least(double lo) { return {lo, HUGE_VAL, false, false}; }       // >= lo
  static Range left_open(double lo, double hi) { return {lo, hi, true, false}; }  // (lo, hi]

  bool has(double v) const {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  // As the reference and the errors say it: "[0, 1]", "(0, 1]", "> 0", ">= 1", "any".
  std::string text() const {
    if (std::isinf(lo) && std::isinf(hi)) return "any";
    if (std::isinf(hi)) return fmt::format("{} {}", lo_open ? ">" : ">=", lo);
    return fmt::format("{}{}, {}{}", lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]");
  }
  // The clause of an error: "must be in (0, 1], got 2"; "" when v is inside.
  std::string why_not(double v, const std::string& got) const {
    if (has(v)) return "";
    if (std::isinf(lo) && std::isinf(hi)) return "must be finite, got " + got;
    if (std::isinf(hi)) return fmt::format("must be {}, got {}", text(), got);
    return fmt::format("must be in {}, got {}", text(), got);
  }
};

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
  // The value's own range for a config built in code or changed by flags: "" or the clause.
  std::function<std::string(const C&)> check;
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

  // A number in `range` (float or double fields; unit for the reference).
  template <class F>
  ConfigSchema& number(std::string name, Field<F> f, Range range, std::string unit,
                       std::string doc) {
    static_assert(std::is_floating_point_v<F>);
    auto write = [f](const C& c) -> json {
      const F v = f(const_cast<C&>(c));
      if constexpr (std::is_same_v<F, float>) return shortest_decimal(v);
      return v;
    };
    return add({std::move(name), "a number", range.text(), std::move(unit), std::move(doc),
                [f, range](const json& v, C& c) -> std::string {
                  if (!v.is_number()) return "must be a number, got " + v.dump();
                  if (std::string why = range.why_not(v.get<double>(), v.dump()); !why.empty())
                    return why;
                  f(c) = F(v.get<double>());
                  return "";
                },
                write,
                [f, range, write](const C& c) {
                  return range.why_not(double(f(const_cast<C&>(c))), write(c).dump());
                }});
  }
  template <class F>
  ConfigSchema& number(std::string name, F C::*m, Range range, std::string unit, std::string doc) {
    return number<F>(std::move(name), member(m), range, std::move(unit), std::move(doc));
  }
  template <class F>
  ConfigSchema& number(std::string name, F C::*m, double min, double max, std::string unit,
                       std::string doc) {
    return number<F>(std::move(name), member(m), Range::in(min, max), std::move(unit),
                     std::move(doc));
  }
  template <class F>
  ConfigSchema& number(std::string name, Field<F> f, double min, double max, std::string unit,
                       std::string doc) {
    return number<F>(std::move(name), f, Range::in(min, max), std::move(unit), std::move(doc));
  }

  // An integer in `range` (int, int64_t or uint64_t fields).
  template <class I>
  ConfigSchema& integer(std::string name, Field<I> f, Range range, std::string doc,
                        std::string unit = "") {
    static_assert(std::is_integral_v<I>);
    return add({std::move(name), "an integer", range.text(), std::move(unit), std::move(doc),
                [f, range](const json& v, C& c) -> std::string {
                  const bool ok =
                      std::is_unsigned_v<I> ? v.is_number_unsigned() : v.is_number_integer();
                  if (!ok)
                    return fmt::format("must be {}, got {}",
                                       std::is_unsigned_v<I> ? "an unsigned integer" : "an integer",
                                       v.dump());
                  if (std::string why = range.why_not(v.get<double>(), v.dump()); !why.empty())
                    return why;
                  f(c) = v.get<I>();
                  return "";
                },
                [f](const C& c) -> json { return f(const_cast<C&>(c)); },
                [f, range](const C& c) {
                  const I v = f(const_cast<C&>(c));
                  return range.why_not(double(v), std::to_string(v));
                }});
  }
  template <class I>
  ConfigSchema& integer(std::string name, I C::*m, Range range, std::string doc,
                        std::string unit = "") {
    return integer<I>(std::move(name), member(m), range, std::move(doc), std::move(unit));
  }
  template <class I>
  ConfigSchema& integer(std::string name, I C::*m, double min, double max, std::string doc,
                        std::string unit = "") {
    return integer<I>(std::move(name), member(m),
                      max >= 1e18 ? Range::at_least(min) : Range::in(min, max), std::move(doc),
                      std::move(unit));
  }
  template <class I>
  ConfigSchema& integer(std::string name, Field<I> f, double min, double max, std::string doc,
                        std::string unit = "") {
    return integer<I>(std::move(name), f, max >= 1e18 ? Range::at_least(min) : Range::in(min, max),
                      std::move(doc), std::move(unit));
  }

  ConfigSchema& boolean(std::string name, Field<bool> f, std::string doc) {
    return add({std::move(name), "a boolean", "true, false", "", std::move(doc),
                [f](const json& v, C& c) -> std::string {
                  if (!v.is_boolean()) return "must be true or false, got " + v.dump();
                  f(c) = v.get<bool>();
                  return "";
                },
                [f](const C& c) -> json { return f(const_cast<C&>(c)); }, nullptr});
  }
  ConfigSchema& boolean(std::string name, bool C::*m, std::string doc) {
    return boolean(std::move(name), member(m), std::move(doc));
  }

  // A string; `choices` empty: any string.
  ConfigSchema& text(std::string name, Field<std::string> f, std::vector<std::string> choices,
                     std::string doc) {
    return add({std::move(name), "a string", choices.empty() ? "any text" : joined(choices), "",
                std::move(doc),
                [f, choices](const json& v, C& c) -> std::string {
                  if (!v.is_string()) return "must be a string, got " + v.dump();
                  const std::string s = v.get<std::string>();
                  if (!choices.empty() && !contains(choices, s))
                    return fmt::format("must be one of {}, got {}", joined(choices), v.dump());
                  f(c) = s;
                  return "";
                },
                [f](const C& c) -> json { return f(const_cast<C&>(c)); },
                [f, choices](const C& c) -> std::string {
                  const std::string& s = f(const_cast<C&>(c));
                  if (choices.empty() || contains(choices, s)) return "";
                  return fmt::format("must be one of {}, got \"{}\"", joined(choices), s);
                }});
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
                [f, names](const C& c) -> json { return names[size_t(f(const_cast<C&>(c)))]; },
                nullptr});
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
         },
         [f, min, max](const C& c) -> std::string {
           const std::vector<V>& v = f(const_cast<C&>(c));
           for (size_t i = 0; i < v.size(); ++i)
             if (!std::isfinite(double(v[i])) || double(v[i]) < min || double(v[i]) > max)
               return fmt::format("[{}] must be in [{}, {}], got {}", i, min, max, v[i]);
           return "";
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
      ConfigKey<C> n{prefix + k.name, k.type, k.values, k.unit, k.doc, nullptr, nullptr, nullptr};
      if (k.read) n.read = [r = k.read, part](const json& v, C& c) { return r(v, part(c)); };
      if (k.write) n.write = [w = k.write, part](const C& c) { return w(part(const_cast<C&>(c))); };
      if (k.check)
        n.check = [ch = k.check, part](const C& c) { return ch(part(const_cast<C&>(c))); };
      keys_.push_back(std::move(n));
    }
    return *this;
  }

  // A key the config's parser reads itself (preset, a nested config): documented only.
  ConfigSchema& handled(std::string name, std::string type, std::string values, std::string doc) {
    return add({std::move(name), std::move(type), std::move(values), "", std::move(doc), nullptr,
                nullptr, nullptr});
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

  // Checks every key's own range on a config built in code or changed by flags: throws E
  // naming `source` and the first key out of range.
  template <class E>
  void check(const C& c, const std::string& source) const {
    for (const ConfigKey<C>& k : keys_) {
      if (!k.check) continue;
      const std::string why = k.check(c);
      if (!why.empty()) throw E(fmt::format("{}: {}", source, key_clause(k.name, why)));
    }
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
  // The one-line notice of an old key name, once per process and name (a tournament of old
  // checkpoints says it once, not once per checkpoint).
  static void notice_rename(const std::string& source, const std::string& old_name,
                            const std::string& name) {
    static std::mutex m;
    static std::set<std::string> told;
    std::lock_guard<std::mutex> lock(m);
    if (!told.insert(old_name).second) return;
    std::fprintf(stderr,
                 "foos: %s: key '%s' is now called '%s'; read as '%s' (as in every other file "
                 "that has it)\n",
                 source.c_str(), old_name.c_str(), name.c_str(), name.c_str());
  }
  // "key 'x' must be ...", or for an element ("[1] must be ...") "key 'x[1]' must be ...".
  static std::string key_clause(const std::string& name, const std::string& why) {
    if (why[0] != '[') return fmt::format("key '{}' {}", name, why);
    const size_t close = why.find(']');
    return fmt::format("key '{}{}' {}", name, why.substr(0, close + 1), why.substr(close + 2));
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
        notice_rename(source, given, name);
      }
      if (const ConfigKey<C>* k = find(name)) {
        if (!k->read) continue;  // the parser's own key
        const std::string why = k->read(v, c);
        if (why.empty()) continue;
        throw E(fmt::format("{}: {}", source, key_clause(given, why)));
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

// A schema built in groups of keys: each group adds its keys, in the order given.
template <class C, class... Group>
ConfigSchema<C> schema_of_groups(Group... add_keys) {
  ConfigSchema<C> s;
  (add_keys(s), ...);
  return s;
}

// The JSON object a config file's text holds; throws E naming `source`: not JSON, or not an
// object ("the <what> must be a JSON object").
template <class E>
nlohmann::json parse_config_object(const std::string& text, const std::string& source,
                                   const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw E(fmt::format("{}: not valid JSON: {}", source, e.what()));
  }
  if (!j.is_object()) throw E(fmt::format("{}: the {} must be a JSON object", source, what));
  return j;
}

// Where a config file's keys apply: the preset its "preset" key names (`preset(name)`, which
// throws E for an unknown one), else `base`.
template <class E, class C, class Preset>
C config_start(const nlohmann::json& j, const C& base, const std::string& source, Preset preset) {
  if (!j.contains("preset")) return base;
  if (!j["preset"].is_string()) throw E(fmt::format("{}: key 'preset' must be a string", source));
  try {
    return preset(j["preset"].template get<std::string>());
  } catch (const E& e) {
    throw E(fmt::format("{}: key 'preset': {}", source, e.what()));
  }
}

}  // namespace foos

#pragma once
// Reading YAML one way only, for the scenario loader (io/scenario_loader.cpp): the checks of a whole
// document (one document, every quote closed, no key twice, no null, no tag but !!str, no alias bomb),
// --set's overrides, numbers as YAML 1.2's core schema writes them, and MapReader, which reads one
// mapping with each key's range and message from its schema declaration and reports any key it was not
// asked about. Every failure is a ConfigError naming the file, line, column, key and value.
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <unordered_set>
#include <vector>

#include "experiments/controllers.hpp"
#include "experiments/schema.hpp"
#include "io/scenario_loader.hpp"
#include "math/number_text.hpp"

namespace quadtrack::yaml_reading {

/// Numbers in messages: integers as they are, reals in %g form (1e+300, 3e-07) with 9 digits or as many
/// more as it takes to read back exactly (math/number_text.hpp).
template <class T>
std::string num(T v) {
  if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else {
    return exact_number(static_cast<double>(v));
  }
}

/// Text safe to print: ASCII as it is; control bytes and bytes that are not UTF-8 as \xNN; every other
/// code point escaped as \uXXXX (\UXXXXXXXX beyond the BMP), so that a zero-width space, a no-break space
/// or a look-alike letter is seen for what it is; an empty string as '' (empty); at most `max` bytes shown.
std::string printable(const std::string& s, std::size_t max = 80);

/// "a[0].b" → "a.0.b": the loader's key in the dotted form --set takes.
std::string dotted(const std::string& key);

struct Context {
  std::string file;
  std::map<std::string, std::string> overridden;  ///< dotted key set from the command line → "--set KEY=VALUE"
  std::set<std::string> replaced;  ///< the keys of `overridden` the file gave too (a --set replaced the file's value)
  /// The chosen controller (controller.type), the one the file names before --set, and whether every
  /// controller's section is read (compare flies them all).
  std::string controller = "underactuated_hinf", file_controller = "underactuated_hinf";
  bool every_controller = false;
  bool reference_optional = false;  ///< a scenario for a controller whose every update brings its setpoint

  std::string where(const YAML::Node& n, const std::string& key) const {
    const std::string k = dotted(key);
    for (const auto& [o, text] : overridden) {
      // The key was set, lies below a key that was set, or (for a whole-section check) holds one.
      if (k == o || k.rfind(o + ".", 0) == 0 || o.rfind(k + ".", 0) == 0) return text;
    }
    std::ostringstream os;
    os << file;
    if (n.IsDefined() && n.Mark().line >= 0) os << ":" << n.Mark().line + 1 << ":" << n.Mark().column + 1;
    return os.str();
  }
  /// Whether a key owned by `owners` (empty: every scenario) is read for the chosen controller. A file
  /// written for one controller and switched to another by --set controller.type keeps its own
  /// controller's sections (unread).
  bool reads(const std::vector<std::string>& owners, const std::string& key) const {
    if (owners.empty() || every_controller) return true;
    bool set_now = false;  // given with --set: for the chosen controller only
    const std::string k = dotted(key);
    for (const auto& [o, text] : overridden) set_now = set_now || k == o || k.rfind(o + ".", 0) == 0;
    for (const std::string& o : owners)
      if (o == controller || (o == file_controller && overridden.count("controller.type") && !set_now)) return true;
    return false;
  }
  /// Whether a key that does not apply to the scenario (its only_if fails) is the file's own controller's,
  /// kept unread because --set controller.type chose a controller that does not own it (reads() above).
  bool kept_for_file_controller(const std::vector<std::string>& owners, const std::string& key) const {
    if (owners.empty() || every_controller || std::find(owners.begin(), owners.end(), controller) != owners.end()) return false;
    return reads(owners, key);
  }
};

std::string show(const YAML::Node& n);

[[noreturn]] void fail(const Context& c, const YAML::Node& n, const std::string& key, const std::string& got,
                       const std::string& expected);

/// "disturbances[2].t_s" → "disturbances[].t_s": the schema's name of a list entry's key.
std::string schema_key(const std::string& key);

/// A plain decimal number as YAML 1.2's core schema writes one: no quotes, no tag, no hex or octal, no
/// leading zero (010 could be ten or eight), no .inf or .nan.
bool plain_decimal(const YAML::Node& n);

/// Why a scalar is not read as a number, for the message ("" when nothing in particular).
std::string not_a_number_because(const YAML::Node& n);

/// Reads the keys of one YAML map and reports any it was not asked about. Every key's range and the
/// "expected ..." of its message come from the scenario schema (experiments/schema.hpp); asking for a
/// key the schema does not declare is a logic_error.
class MapReader {
 public:
  MapReader(const Context& c, YAML::Node node, std::string path) : c_(c), node_(node), path_(std::move(path)) {
    if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap())
      fail(c_, node_, path_.empty() ? "(top level)" : path_, show(node_), "a mapping of keys");
  }

  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  const std::string& path() const { return path_; }
  const Field& declaration(const std::string& k) const { return field(schema_key(key(k))); }
  bool has(const std::string& k) {
    used_.insert(k);
    const bool present = node_.IsMap() && node_[k].IsDefined() && !node_[k].IsNull();
    if (present) owned(k);
    return present;
  }
  YAML::Node node(const std::string& k) {
    used_.insert(k);
    return node_.IsMap() ? node_[k] : YAML::Node();
  }
  const YAML::Node& self() const { return node_; }

  double number(const std::string& k, double def) {
    if (!has(k)) return def;
    const Field& f = declaration(k);
    return to_number(node(k), key(k), f.range, f.unit);
  }
  int integer(const std::string& k, int def) {
    if (!has(k)) return def;
    const Field& f = declaration(k);
    return static_cast<int>(to_number(node(k), key(k), f.range, f.unit));
  }
  std::string text(const std::string& k, const std::string& def) {
    if (!has(k)) return def;
    const YAML::Node n = node(k);
    if (!n.IsScalar()) fail(c_, n, key(k), show(n), "a string");
    if (n.Tag() != "?" && n.Tag() != "!" && n.Tag() != "tag:yaml.org,2002:str")
      fail(c_, n, key(k), show(n), "a string without an explicit tag (" + printable(n.Tag()) + ")");
    return n.Scalar();
  }
  /// A word from the declaration's choices (or `options` where the choices are known only at run time).
  std::string choice(const std::string& k, const std::string& def, std::vector<std::string> options = {}) {
    if (options.empty()) options = declaration(k).range.choices;
    const std::string v = text(k, def);
    for (const std::string& o : options)
      if (o == v) return v;
    std::string list;
    for (const std::string& o : options) list += (list.empty() ? "" : "|") + o;
    fail(c_, node(k), key(k), v.empty() ? printable(v) : "'" + printable(v) + "'", "one of " + list);
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector(const std::string& k, const Eigen::Matrix<double, N, 1>& def) {
    if (!has(k)) return def;
    Field f = declaration(k);
    f.range.count = N;  // plant.inertia_scale: one factor, or this list of them
    const std::vector<double> l = list(k, f);
    return Eigen::Matrix<double, N, 1>(l.data());
  }
  /// The list of f.range.count numbers at `k`, each in f's range.
  std::vector<double> list(const std::string& k, const Field& f) {
    const YAML::Node n = node(k);
    Range each = f.range;
    each.count = 0;
    if (!n.IsSequence() || static_cast<int>(n.size()) != f.range.count)
      fail(c_, n, key(k), show(n), "a list of " + num(f.range.count) + ": " + each.expected(f.unit));
    std::vector<double> v(static_cast<std::size_t>(f.range.count));
    for (int i = 0; i < f.range.count; ++i) v[static_cast<std::size_t>(i)] = to_number(n[i], key(k), each, f.unit, i);
    return v;
  }
  /// The value of a present key `k` as its declaration `f` says: a number or list in its range, a flag,
  /// one of its words (a registered controller's name where it lists none), or a string.
  Binding::Value value(const std::string& k, const Field& f) {
    switch (f.range.kind) {
      case Range::Kind::boolean: return boolean(k, false);
      case Range::Kind::choice: return choice(k, "", f.range.choices.empty() ? controller_names() : f.range.choices);
      case Range::Kind::text: return text(k, "");
      case Range::Kind::section: throw std::logic_error("the section " + f.key + " is bound to a value");
      default: return f.range.count > 0 ? Binding::Value(list(k, f)) : Binding::Value(to_number(node(k), key(k), f.range, f.unit));
    }
  }
  bool boolean(const std::string& k, bool def) {
    if (!has(k)) return def;
    const YAML::Node n = node(k);
    // YAML 1.2's core schema: true or false (yaml-cpp would also take yes/no/on/off/y/n, YAML 1.1's).
    if (n.IsScalar() && n.Tag() == "?") {
      const std::string& t = n.Scalar();
      if (t == "true" || t == "True" || t == "TRUE") return true;
      if (t == "false" || t == "False" || t == "FALSE") return false;
    }
    fail(c_, n, key(k), show(n) + not_a_number_because(n), "true or false");
  }

  /// A key of another controller's: refused if present (naming who reads it), not listed as accepted.
  void refuse_if_present(const std::string& k) const {
    if (node_.IsMap() && node_[k].IsDefined() && !node_[k].IsNull()) owned(k);
  }

  /// Keys this mapping accepts besides those read (for the "expected one of" list).
  void allow(const std::string& k) { used_.insert(k); }

  void finish() const {
    if (!node_.IsMap()) return;
    for (const auto& kv : node_) {
      const std::string k = kv.first.as<std::string>();
      if (!used_.count(k)) {
        std::string known;
        for (const std::string& u : used_) known += (known.empty() ? "" : ", ") + u;
        fail(c_, kv.first, key(printable(k)), "an unknown key",
             known.empty() ? "no keys here (this mapping takes none)" : "one of: " + known);
      }
    }
  }

  /// The number at `n` if the range admits it; the message (built only then) names `k`, or `k[index]`.
  double to_number(const YAML::Node& n, const std::string& k, const Range& range, const std::string& unit,
                   int index = -1) const {
    double v = 0.0;
    bool parsed = plain_decimal(n);
    if (parsed) {
      try {
        v = n.as<double>();
      } catch (const YAML::Exception&) {
        parsed = false;
      }
    }
    if (parsed && range.kind == Range::Kind::integer && n.Scalar().find_first_of(".eE") != std::string::npos)
      parsed = false;  // 6.0 or 1e1 for an integer key: write the integer
    if (!parsed || !range.admits(v))
      fail(c_, n, index < 0 ? k : k + "[" + num(index) + "]", show(n) + not_a_number_because(n), range.expected(unit));
    return v;
  }

 private:
  /// A key present for a controller that does not read it is refused, naming who does.
  void owned(const std::string& k) const {
    const std::string full = schema_key(key(k));
    if (!declared(full)) return;  // the caller reads it through its own declaration (or reports it unknown)
    const Field& f = field(full);
    if (c_.reads(f.owners, key(k))) return;
    std::string who;
    for (const std::string& o : f.owners) who += (who.empty() ? "" : " or ") + o;
    fail(c_, node_[k], key(k), "a setting of " + who,
         "only the chosen controller's (controller.type = " + c_.controller +
             "); remove it, or choose that controller (compare, which flies every controller, reads every section)");
  }

  const Context& c_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> used_;
};

/// Runs a struct's own validate() (the one place its cross-field rules live, e.g. gamma > omega_u, N2 >=
/// Nu) and reports a failure at the key its message starts with ("KEY = VALUE: expected ..."), with the
/// file and line of that key.
template <class F>
void validated_at(const Context& c, MapReader& r, F&& validate) {
  try {
    validate();
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    const auto eq = msg.find(" = "), colon = msg.find(": expected ");
    if (eq == std::string::npos || colon == std::string::npos || colon < eq) throw ConfigError(r.key("") + " " + msg);
    const std::string k = msg.substr(0, eq);
    fail(c, r.node(k), r.key(k), msg.substr(eq + 3, colon - eq - 3), msg.substr(colon + 11));
  }
}

/// Whether `text` holds a second YAML document (its 0-based line in `second_line`): a document marker, `---`
/// or `...` at column 0 followed by a space, a tab or the end of the line, after the first document's
/// content (or anything after a `...`). The YAML spec forbids such a line inside any scalar
/// (c-forbidden), so the lines say it without a second parse (a parse costs seconds for a large file).
bool has_second_document(const std::string& text, int& second_line, const std::string&);

/// yaml-cpp 0.7 accepts a quote left open at the end of the text, silently swallowing every key after it
/// into one string: each quoted scalar of the tree (keys too) must close in `text` where it starts.
void check_quotes(const YAML::Node& n, const std::string& text, const std::string& label,
                  std::unordered_set<long>* seen = nullptr);

/// Refuses what cannot be read one way only, anywhere in a document: a key given twice (yaml-cpp keeps
/// the first and would never look at the second), a key present with no value (null: the default or an
/// omission?), a key that is not a plain scalar. `where(node)` names the place in messages. Counts
/// nodes so that an alias bomb is refused instead of walked for ever.
template <class Where>
void check_tree(const YAML::Node& n, const std::string& path, const Where& where, long* budget = nullptr, int depth = 0) {
  long local = 10000000;
  long& left = budget ? *budget : local;
  if (--left < 0)
    throw ConfigError(where(n) + ": the document expands to more than 10,000,000 nodes (aliases?); a scenario is smaller");
  // A scenario nests at most 5 levels (controller.inner.weights.Q[i][j]); 64 leaves room and keeps the
  // walk's recursion shallow.
  if (depth > 64)
    throw ConfigError(where(n) + ": " + (path.empty() ? "(top level)" : path) + ": nested deeper than 64 levels; a scenario nests at most 5");
  // An explicit tag (!!map, !!seq, !!int, !custom) would change what a value means; yaml-cpp keeps the
  // tag but reads the value as if it were not there. Only !!str (on text) is honoured; the rest refused.
  if (!n.IsScalar() && n.IsDefined() && !n.IsNull() && n.Tag() != "?" && !n.Tag().empty())
    throw ConfigError(where(n) + ": " + (path.empty() ? "(top level)" : path) + ": an explicit YAML tag " + printable(n.Tag()) +
                      "; write the value without a tag");
  if (n.IsScalar() && n.Tag() != "?" && n.Tag() != "!" && n.Tag() != "tag:yaml.org,2002:str")
    throw ConfigError(where(n) + ": " + (path.empty() ? "(top level)" : path) + ": an explicit YAML tag " + printable(n.Tag()) +
                      " on " + show(n) + "; write the value without a tag (only !!str, on text, is honoured)");
  if (n.IsMap()) {
    std::map<std::string, int> first_line;
    for (const auto& kv : n) {
      if (!kv.first.IsScalar())
        throw ConfigError(where(kv.first) + ": " + (path.empty() ? "(top level)" : path) + ": a key must be a plain name, got " + show(kv.first));
      const std::string k = kv.first.Scalar();
      const std::string full = path.empty() ? printable(k) : path + "." + printable(k);
      const auto [it, inserted] = first_line.emplace(k, kv.first.Mark().line + 1);
      if (!inserted)
        throw ConfigError(where(kv.first) + ": " + full + ": given twice (first at line " + num(it->second) +
                          "); a key may appear once");
      if (!kv.second.IsDefined() || kv.second.IsNull())
        throw ConfigError(where(kv.first) + ": " + full + ": present with no value; give a value, or remove the key to use its default");
      check_tree(kv.second, full, where, &left, depth + 1);
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string full = path + "[" + num(i) + "]";
      if (!n[i].IsDefined() || n[i].IsNull())
        throw ConfigError(where(n[i].IsDefined() ? n[i] : n) + ": " + full + ": an empty entry (null) in a list");
      check_tree(n[i], full, where, &left, depth + 1);
    }
  }
}

void apply_override(YAML::Node& root, const std::string& assignment, Context& c, const std::set<long>& aliased);

/// Line and column (1-based) of byte `at` of `text`.
std::string position(const std::string& text, std::size_t at);

/// The offset of the first byte that is not part of well-formed UTF-8, or npos.
std::size_t first_invalid_utf8(const std::string& s);

}  // namespace quadtrack::yaml_reading

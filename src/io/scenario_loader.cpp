#include "io/scenario_loader.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <unordered_set>

#include "control/cascade.hpp"
#include "model/presets.hpp"
#include "experiments/runner.hpp"
#include "experiments/campaign.hpp"
#include "experiments/controllers.hpp"
#include "experiments/schema.hpp"
#include "io/outputs.hpp"

namespace quadtrack {

namespace {

/// Numbers in messages: integers as they are, reals with %g-style shortest forms (1e+300, 3e-07).
template <class T>
std::string num(T v) {
  if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
    return buf;
  }
}

/// Text safe to print: ASCII as it is; control bytes and bytes that are not UTF-8 as \xNN; every other
/// code point escaped as \uXXXX (\UXXXXXXXX beyond the BMP), so that a zero-width space, a no-break space
/// or a look-alike letter is seen for what it is; an empty string as '' (empty); at most `max` bytes shown.
std::string printable(const std::string& s, std::size_t max = 80) {
  if (s.empty()) return "'' (empty)";
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (out.size() >= max) {
      out += "... (" + std::to_string(s.size()) + " bytes)";
      break;
    }
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
      continue;
    }
    // A well-formed multi-byte UTF-8 sequence: its code point, escaped.
    const int len = c >= 0xf0 && c < 0xf5 ? 4 : c >= 0xe0 && c < 0xf0 ? 3 : c >= 0xc2 && c < 0xe0 ? 2 : 0;
    bool ok = len > 0 && i + len <= s.size();
    for (int k = 1; ok && k < len; ++k) ok = (static_cast<unsigned char>(s[i + k]) & 0xc0) == 0x80;
    char buf[16];
    if (ok) {
      unsigned long cp = c & (len == 2 ? 0x1f : len == 3 ? 0x0f : 0x07);
      for (int k = 1; k < len; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3f);
      std::snprintf(buf, sizeof buf, cp > 0xffff ? "\\U%08lx" : "\\u%04lx", cp);
      i += static_cast<std::size_t>(len - 1);
    } else {
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
    }
    out += buf;
  }
  return out;
}

/// "a[0].b" → "a.0.b": the loader's key in the dotted form --set takes.
std::string dotted(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '[') out += '.';
    else if (c != ']') out += c;
  }
  return out;
}

struct Context {
  std::string file;
  std::map<std::string, std::string> overridden;  ///< dotted key set from the command line → "--set KEY=VALUE"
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
};

std::string show(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "null";
  if (n.IsScalar()) return n.Scalar().empty() ? printable("") : "'" + printable(n.Scalar()) + "'";
  if (n.IsSequence() && n.size() > 32) return "a list of " + num(n.size()) + " entries";
  if (n.IsMap() && n.size() > 32) return "a mapping of " + num(n.size()) + " keys";
  YAML::Emitter e;
  e << YAML::Flow << n;
  return printable(e.c_str());
}

[[noreturn]] void fail(const Context& c, const YAML::Node& n, const std::string& key, const std::string& got,
                       const std::string& expected) {
  throw ConfigError(c.where(n, key) + ": " + key + ": got " + got + ", expected " + expected);
}

/// "disturbances[2].t_s" → "disturbances[].t_s": the schema's name of a list entry's key.
std::string schema_key(const std::string& key) {
  std::string out;
  bool in_index = false;
  for (char ch : key) {
    if (ch == '[') in_index = true, out += '[';
    else if (ch == ']') in_index = false, out += ']';
    else if (!in_index) out += ch;
  }
  return out;
}

/// A plain decimal number as YAML 1.2's core schema writes one: no quotes, no tag, no hex or octal, no
/// leading zero (010 could be ten or eight), no .inf or .nan.
bool plain_decimal(const YAML::Node& n) {
  if (!n.IsScalar() || n.Tag() != "?") return false;  // "!" is a quoted scalar; anything else an explicit tag
  const std::string& t = n.Scalar();
  std::size_t i = 0;
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  const std::size_t int_start = i;
  while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
  const std::size_t int_digits = i - int_start;
  if (int_digits > 1 && t[int_start] == '0') return false;
  std::size_t frac_digits = 0;
  if (i < t.size() && t[i] == '.') {
    ++i;
    while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i, ++frac_digits;
  }
  if (int_digits + frac_digits == 0) return false;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    const std::size_t e0 = i;
    while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
    if (i == e0) return false;
  }
  return i == t.size();
}

/// Why a scalar is not read as a number, for the message ("" when nothing in particular).
std::string not_a_number_because(const YAML::Node& n) {
  if (!n.IsScalar()) return "";
  if (n.Tag() == "!") return " (a quoted string, not a number)";
  if (n.Tag() != "?") return " (an explicit tag " + printable(n.Tag()) + ": write the number plainly)";
  const std::string& t = n.Scalar();
  const std::size_t d = t.find_first_not_of("+-");
  if (d != std::string::npos && t.size() > d + 1 && t[d] == '0' && std::isdigit(static_cast<unsigned char>(t[d + 1])))
    return " (a leading zero is ambiguous: octal or decimal?)";
  return "";
}

/// Reads the keys of one YAML map and reports any it was not asked about. Every key's range and the
/// "expected ..." of its message come from the scenario schema (experiments/schema.hpp); asking for a
/// key the schema does not declare is a logic_error.
class MapReader {
 public:
  MapReader(const Context& c, YAML::Node node, std::string path, std::string when = "")
      : c_(c), node_(node), path_(std::move(path)), when_(std::move(when)) {
    if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap())
      fail(c_, node_, path_.empty() ? "(top level)" : path_, show(node_), "a mapping of keys");
  }

  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  const Field& declaration(const std::string& k) const { return field(schema_key(key(k)), when_); }
  void set_when(std::string when) { when_ = std::move(when); }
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
    const YAML::Node n = node(k);
    const Field& f = declaration(k);
    Range each = f.range;
    each.count = 0;
    if (!n.IsSequence() || static_cast<int>(n.size()) != N)
      fail(c_, n, key(k), show(n), "a list of " + num(N) + ": " + each.expected(f.unit));
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = to_number(n[i], key(k), each, f.unit, i);
    return v;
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
    const Field& f = field(full, when_);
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
  std::string when_;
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
bool has_second_document(const std::string& text, int& second_line, const std::string&) {
  bool content = false, ended = false;
  int line = 0;
  for (std::size_t start = 0; start <= text.size(); ++line) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string_view l(text.data() + start, end - start);
    const auto marker = [&](const char* m) {
      return l.rfind(m, 0) == 0 && (l.size() == 3 || l[3] == ' ' || l[3] == '\t' || l[3] == '\r');
    };
    const std::size_t first = l.find_first_not_of(" \t\r");
    const bool blank = first == std::string_view::npos || l[first] == '#';
    if (marker("---")) {
      if (content || ended) {
        second_line = line;
        return true;
      }
      const std::size_t rest = l.find_first_not_of(" \t\r", 3);
      content = rest != std::string_view::npos && l[rest] != '#';  // "--- value" starts with content
    } else if (marker("...")) {
      ended = ended || content;
    } else if (!blank && !(l.rfind('%', 0) == 0 && !content)) {  // a directive before the content is not content
      if (ended) {
        second_line = line;
        return true;
      }
      content = true;
    }
    if (end == text.size()) break;
    start = end + 1;
  }
  return false;
}

/// yaml-cpp 0.7 accepts a quote left open at the end of the text, silently swallowing every key after it
/// into one string: each quoted scalar of the tree (keys too) must close in `text` where it starts.
void check_quotes(const YAML::Node& n, const std::string& text, const std::string& label,
                  std::unordered_set<long>* seen = nullptr) {
  // An alias is the node it names (the same mark): each node is looked at once, so an alias bomb costs
  // its distinct nodes, not its expansion.
  std::unordered_set<long> local;
  std::unordered_set<long>& visited = seen ? *seen : local;
  if (n.IsDefined() && !n.IsScalar() && n.Mark().pos >= 0 && !visited.insert(n.Mark().pos).second) return;
  const auto check = [&](const YAML::Node& s) {
    if (!s.IsScalar() || s.Tag() == "?" || s.Mark().pos < 0 || static_cast<std::size_t>(s.Mark().pos) >= text.size()) return;
    const std::size_t pos = static_cast<std::size_t>(s.Mark().pos);
    const char q = text[pos];
    if (q != '"' && q != '\'') return;
    for (std::size_t i = pos + 1; i < text.size(); ++i) {
      if (q == '"' && text[i] == '\\') ++i;                                      // \" and \\ inside "..."
      else if (q == '\'' && text[i] == '\'' && i + 1 < text.size() && text[i + 1] == '\'') ++i;  // '' inside '...'
      else if (text[i] == q) return;
    }
    throw ConfigError(label + ":" + num(s.Mark().line + 1) + ":" + num(s.Mark().column + 1) +
                      ": malformed YAML: a quoted string that is never closed");
  };
  if (n.IsMap()) {
    for (const auto& kv : n) {
      check(kv.first);
      check_quotes(kv.second, text, label, &visited);
    }
  } else if (n.IsSequence()) {
    for (const auto& e : n) check_quotes(e, text, label, &visited);
  } else {
    check(n);
  }
}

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

void apply_override(YAML::Node& root, const std::string& assignment, Context& c, const std::set<long>& aliased) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set " + assignment + ": expected KEY=VALUE with a dotted key, e.g. plant.mass_scale=1.4");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  const std::string shown = "--set " + printable(key) + "=" + (text.empty() ? std::string() : printable(text, 60));
  YAML::Node value;
  try {
    int line = 0;
    if (has_second_document(assignment.substr(eq + 1), line, shown))
      throw ConfigError(shown + ": the value holds more than one YAML document");
    value = YAML::Load(assignment.substr(eq + 1));
    check_quotes(value, assignment.substr(eq + 1), shown);
  } catch (const YAML::DeepRecursion& e) {
    throw ConfigError(shown + ": the value is nested deeper than the parser's limit of " + num(e.depth()) + " levels");
  } catch (const YAML::Exception& e) {
    throw ConfigError(shown + ": the value is not valid YAML: " + e.msg);
  }
  if (!value.IsDefined() || value.IsNull())
    throw ConfigError(shown + ": no value (null); to use the default, leave the key out");
  check_tree(value, printable(key), [&](const YAML::Node&) { return shown; });
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw ConfigError(shown + ": empty segment in the dotted key");
    parts.push_back(p);
  }
  // yaml-cpp shares one node between an anchor and its aliases, and assigning to a node changes it in
  // every place that shares it. So a shared node on the way is first replaced, at this place only, by a
  // copy of itself: in a mapping by removing the key and adding it again, in a list by rebuilding the
  // list around the copy (the list itself is unshared by then, so assigning to it changes one place).
  const auto shared = [&](const YAML::Node& n) { return n.IsDefined() && aliased.count(n.Mark().pos) > 0; };
  YAML::Node cur = root;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    const bool last = i + 1 == parts.size();
    if (cur.IsSequence()) {
      std::size_t idx = 0;
      try {
        idx = std::stoul(p);
      } catch (...) {
        throw ConfigError(shown + ": '" + printable(p) + "' must be an index into a list");
      }
      if (p.find_first_not_of("0123456789") != std::string::npos)
        throw ConfigError(shown + ": '" + printable(p) + "' must be an index into a list");
      if (idx >= cur.size())
        throw ConfigError(shown + ": index " + p + " is past the end of a list of " + num(cur.size()));
      if (last || shared(cur[idx])) {
        YAML::Node rebuilt(YAML::NodeType::Sequence);
        for (std::size_t j = 0; j < cur.size(); ++j) rebuilt.push_back(j != idx ? cur[j] : last ? value : YAML::Clone(cur[j]));
        cur = rebuilt;
      }
      if (!last) {
        YAML::Node next = cur[idx];
        cur.reset(next);
      }
      continue;
    }
    if (cur.IsDefined() && !cur.IsNull() && !cur.IsMap())
      throw ConfigError(shown + ": '" + printable(p) + "' is below a value that is not a mapping");
    const bool present = cur.IsMap() && cur[p].IsDefined();
    if (present && shared(cur[p])) {
      const YAML::Node copy = last ? value : YAML::Clone(cur[p]);
      cur.remove(p);
      cur[p] = copy;
    } else if (last) {
      cur[p] = value;
    }
    if (!last) {
      YAML::Node next = cur[p];
      cur.reset(next);
    }
  }
  c.overridden[key] = shown;
}

template <int R, int C>
Eigen::Matrix<double, R, C> read_matrix(const Context& c, const YAML::Node& n, const std::string& key) {
  const std::string exp = "a " + num(R) + "x" + num(C) + " matrix as a list of " +
                          num(R) + " rows of " + num(C) + " finite numbers";
  if (!n.IsSequence() || static_cast<int>(n.size()) != R) fail(c, n, key, show(n), exp);
  Eigen::Matrix<double, R, C> m;
  for (int i = 0; i < R; ++i) {
    if (!n[i].IsSequence() || static_cast<int>(n[i].size()) != C) fail(c, n[i], key + "[" + num(i) + "]", show(n[i]), exp);
    for (int j = 0; j < C; ++j) {
      double v = 0;
      bool ok = n[i][j].IsScalar();
      if (ok) {
        try {
          v = n[i][j].as<double>();
        } catch (const YAML::Exception&) {
          ok = false;
        }
      }
      if (!ok || !std::isfinite(v)) fail(c, n[i][j], key + "[" + num(i) + "][" + num(j) + "]", show(n[i][j]), "a finite number");
      m(i, j) = v;
    }
  }
  return m;
}

HinfGeneralWeights read_general_weights(const Context& c, YAML::Node n, const std::string& path) {
  MapReader r(c, n, path);
  HinfGeneralWeights w;
  for (const char* k : {"Q", "S", "R", "gamma"})
    if (!r.has(k)) fail(c, n, r.key(k), "nothing", "Q (12x12), S (12x4), R (4x4) and gamma");
  w.Q = read_matrix<12, 12>(c, r.node("Q"), r.key("Q"));
  w.S = read_matrix<12, 4>(c, r.node("S"), r.key("S"));
  w.R = read_matrix<4, 4>(c, r.node("R"), r.key("R"));
  w.gamma = r.number("gamma", 0.0);
  r.finish();
  try {
    synthesize_hinf(w);
  } catch (const HinfInfeasible& e) {
    throw ConfigError(c.where(n, path) + ": " + path + ": " + e.what());
  }
  return w;
}

Disturbance read_disturbance(const Context& c, YAML::Node n, const std::string& path) {
  MapReader r(c, n, path);
  Disturbance d;
  const std::string type = r.choice("type", "step");
  d.type = type == "step"               ? DisturbanceType::step
           : type == "ramp"             ? DisturbanceType::ramp
           : type == "pulse"            ? DisturbanceType::pulse
           : type == "one_minus_cosine" ? DisturbanceType::one_minus_cosine
                                        : DisturbanceType::dryden;
  d.t_s = r.number("t_s", 0.0);
  if (d.type == DisturbanceType::dryden) {
    d.duration_s = r.number("duration_s", 0.0);
    d.airspeed_mps = r.number("airspeed_mps", d.airspeed_mps);
    d.altitude_m = r.number("altitude_m", d.altitude_m);
    if (d.altitude_m > 304.8) fail(c, r.node("altitude_m"), r.key("altitude_m"), num(d.altitude_m), "at most 304.8 m (1000 ft)");
    d.wind_speed_20ft_mps = r.number("wind_speed_20ft_mps", d.wind_speed_20ft_mps);
    d.seed = static_cast<unsigned long>(r.integer("seed", 1));
    for (const char* k : {"force_n", "moment_nm"})
      if (r.has(k)) fail(c, r.node(k), r.key(k), show(r.node(k)), "no force or moment: Dryden turbulence acts through plant.linear_drag_nspm");
    r.finish();
    return d;
  }
  if (d.type != DisturbanceType::step) {
    if (!r.has("duration_s")) fail(c, n, r.key("duration_s"), "nothing", "a duration > 0 [s] for a " + type);
    d.duration_s = r.number("duration_s", 0.0);
    if (!(d.duration_s > 0))
      fail(c, r.node("duration_s"), r.key("duration_s"), show(r.node("duration_s")), "a duration > 0 [s] for a " + type);
  } else if (r.has("duration_s")) {
    fail(c, r.node("duration_s"), r.key("duration_s"), show(r.node("duration_s")),
         "no duration for a step (it is persistent); use type: pulse");
  }
  d.force_n = r.vector<3>("force_n", Vector3d::Zero());
  d.moment_nm = r.vector<3>("moment_nm", Vector3d::Zero());
  r.finish();
  return d;
}

Scenario read_scenario(const YAML::Node& root, Context& c) {
  Scenario s;
  s.source_file = c.file;
  MapReader top(c, root, "");
  if (!root.IsMap()) fail(c, root, "(top level)", show(root), "a mapping with the scenario keys");
  s.name = top.text("name", "unnamed");
  if (!valid_scenario_name(s.name))
    fail(c, top.node("name"), "name", show(top.node("name")),
         "a plain name: 1 to 100 letters, digits, '.', '_' or '-', starting with a letter or digit (it names "
         "output directories such as results/<name>; put free text in description)");
  s.description = top.text("description", "");
  s.duration_s = top.number("duration_s", s.duration_s);

  bool preset_rotors = false;  // a preset brings rotors: plant.actuator defaults to them
  YAML::Node aero_node;        // vehicle.aero, for a message about it once the actuator is known
  YAML::Node arm_node;         // vehicle.arm_length_m when written, checked against a rotor table
  bool arm_written = false;
  {
    MapReader v(c, top.node("vehicle"), "vehicle");
    if (v.has("preset")) {
      std::string names;
      for (const VehiclePreset& p : vehicle_presets()) names += (names.empty() ? "" : "|") + p.name;
      const std::string name = v.text("preset", "");
      const VehiclePreset* preset = find_vehicle_preset(name);
      if (!preset) fail(c, v.node("preset"), v.key("preset"), "'" + name + "'", "one of " + names);
      s.vehicle = preset->vehicle;  // every field below may override it
      s.plant.actuator = preset->actuator;
      preset_rotors = true;
    }
    s.vehicle.mass_kg = v.number("mass_kg", s.vehicle.mass_kg);
    s.vehicle.arm_length_m = v.number("arm_length_m", s.vehicle.arm_length_m);
    s.vehicle.gravity_mps2 = v.number("gravity_mps2", s.vehicle.gravity_mps2);
    // The paper's Table 1 inertia (the default) has Izz = 0.0084 > Ixx + Iyy = 0.008, which no rigid body
    // has, and RotorPy's Crazyflie (the crazyflie2 preset) Izz = 2.89e-5 > 2 x 1.43e-5. An inertia taken
    // from such a source unchanged is flown as given (inertia_check defaults to positive_definite); one a
    // scenario writes must be a rigid body's unless the scenario says inertia_check: positive_definite.
    const auto rigid = [](const Vector3d& J) {
      for (int i = 0; i < 3; ++i)
        if (J[i] > (J[(i + 1) % 3] + J[(i + 2) % 3]) * (1 + 1e-12)) return false;
      return true;
    };
    const bool table1 = !v.has("inertia_kgm2") && !rigid(s.vehicle.inertia_kgm2);
    s.vehicle.inertia_kgm2 = v.vector<3>("inertia_kgm2", s.vehicle.inertia_kgm2);
    s.rigid_body_inertia = v.choice("inertia_check", table1 ? "positive_definite" : "rigid_body") == "rigid_body";
    {
      MapReader a(c, v.node("aero"), "vehicle.aero");
      AeroParams& ae = s.vehicle.aero;
      ae.enabled = a.boolean("enabled", ae.enabled);
      ae.parasitic_drag = a.vector<3>("parasitic_drag_n_s2_per_m2", ae.parasitic_drag);
      ae.rotor_drag = a.number("rotor_drag_n_s2_per_m", ae.rotor_drag);
      ae.induced_inflow = a.number("induced_inflow_n_s2_per_m", ae.induced_inflow);
      ae.translational_lift = a.number("translational_lift_n_s2_per_m2", ae.translational_lift);
      ae.flapping_moment = a.number("flapping_moment_n_s2", ae.flapping_moment);
      a.finish();
      aero_node = v.node("aero");
    }
    arm_written = v.has("arm_length_m");
    if (arm_written) arm_node = v.node("arm_length_m");
    if (s.rigid_body_inertia) {
      // A rigid body's principal moments obey the triangle inequality (I_x = ∫(y² + z²) dm ≤ I_y + I_z,
      // equal for a lamina). Relative slack 1e-12: a lamina written in decimals rounds either way.
      const Vector3d& J = s.vehicle.inertia_kgm2;
      for (int i = 0; i < 3; ++i) {
        const double others = J[(i + 1) % 3] + J[(i + 2) % 3];
        if (J[i] > others * (1 + 1e-12))
          fail(c, v.node("inertia_kgm2"), v.key("inertia_kgm2"),
               v.has("inertia_kgm2") ? show(v.node("inertia_kgm2"))
                                     : "[" + num(J[0]) + ", " + num(J[1]) + ", " + num(J[2]) + "] (not written: the default or the preset's)",
               "principal moments of a rigid body: each at most the sum of the other two (" +
                   std::string("xyz").substr(i, 1) + ": " + num(J[i]) + " > " + num(others) +
                   "); or set vehicle.inertia_check: positive_definite to fly a model that is not one (the paper's Table 1 is not)");
      }
    }
    v.finish();
  }
  {
    MapReader p(c, top.node("plant"), "plant");
    s.plant.mass_scale = p.number("mass_scale", 1.0);
    s.plant.linear_drag_nspm = p.vector<3>("linear_drag_nspm", Vector3d::Zero());
    if (p.has("inertia_scale") && p.node("inertia_scale").IsSequence()) {
      s.plant.inertia_scale = p.vector<3>("inertia_scale", Vector3d::Ones());
    } else {
      s.plant.inertia_scale = Vector3d::Constant(p.number("inertia_scale", 1.0));
    }
    if (p.has("cross_inertia_kgm2")) {
      MapReader x(c, p.node("cross_inertia_kgm2"), "plant.cross_inertia_kgm2");
      s.plant.cross_inertia_kgm2 = Vector3d(x.number("xy", 0.0), x.number("xz", 0.0), x.number("yz", 0.0));
      x.finish();
    } else {
      p.node("cross_inertia_kgm2");
    }
    MapReader actuator_reader(c, p.node("actuator"), "plant.actuator");
    MapReader& a = actuator_reader;
    ActuatorParams& ap = s.plant.actuator;
    const std::string mode = a.choice("mode", preset_rotors ? "rotors" : "wrench");
    ap.mode = mode == "wrench" ? ActuatorMode::wrench : ActuatorMode::rotors;
    if (ap.mode == ActuatorMode::wrench) {
      ap.thrust_min_n = a.number("thrust_min_n", ap.thrust_min_n);
      ap.thrust_max_n = a.number("thrust_max_n", ap.thrust_max_n);
      if (ap.thrust_max_n <= ap.thrust_min_n)
        fail(c, a.node("thrust_max_n"), a.key("thrust_max_n"), num(ap.thrust_max_n),
             "a thrust above thrust_min_n = " + num(ap.thrust_min_n));
      ap.torque_max_nm = a.vector<3>("torque_max_nm", ap.torque_max_nm);
    } else {
      // The rotor table: `rotors` as written, or the `layout` shorthand's expansion (a preset's table
      // unless the scenario gives either).
      if (a.has("layout") && a.has("rotors"))
        fail(c, a.node("layout"), a.key("layout"), show(a.node("layout")),
             "no value beside plant.actuator.rotors (the layout is a shorthand for a rotor table: give one of them)");
      if (a.has("layout")) {
        ap.layout = a.choice("layout", "plus") == "plus" ? RotorLayout::plus : RotorLayout::x;
      } else if (a.has("rotors")) {
        const YAML::Node rows = a.node("rotors");
        if (!rows.IsSequence() || rows.size() != 4)
          fail(c, rows, a.key("rotors"), show(rows),
               "a list of 4 rotors {position_m: [x, y, z], direction: +1|-1} (quadtrack flies quadrotors)");
        ap.layout = RotorLayout::table;
        for (std::size_t k = 0; k < 4; ++k) {
          const std::string path = a.key("rotors") + "[" + num(k) + "]";
          MapReader w(c, rows[k], path);
          RotorSpec& r = ap.rotors[k];
          if (!w.has("position_m")) fail(c, rows[k], path + ".position_m", "nothing", "a list of 3 numbers [m]");
          r.position_m = w.vector<3>("position_m", Vector3d::Zero());
          if (!w.has("direction"))
            fail(c, rows[k], path + ".direction", "nothing",
                 "+1 (drag torque on the body along +z_B: spins clockwise seen from above) or -1");
          // A plain number equal to +1 or -1 (1.0 too, as a float array from Python writes it).
          const YAML::Node d = w.node("direction");
          double value = 0.0;
          if (d.IsScalar() && d.Tag() == "?" && plain_decimal(d)) {
            try {
              value = d.as<double>();
            } catch (const YAML::Exception&) {
              value = 0.0;
            }
          }
          if (value == 1.0 || value == -1.0) {
            r.direction = value > 0 ? 1 : -1;
          } else {
            fail(c, d, path + ".direction", show(d),
                 "+1 (drag torque on the body along +z_B: spins clockwise seen from above) or -1");
          }
          r.thrust_coefficient = w.number("thrust_coefficient_n_s2", 0.0);
          r.moment_coefficient = w.number("moment_coefficient_nm_s2", 0.0);
          w.finish();
        }
      } else if (!preset_rotors) {
        ap.layout = RotorLayout::plus;
      }
      ap.motor_time_constant_s = a.number("motor_time_constant_s", ap.motor_time_constant_s);
      if (a.has("thrust_coefficient_n_s2") || ap.thrust_coefficient > 0) {
        // The datasheet model: thrust k_F ω², drag torque k_M ω², motor lag on ω. The thrust-level keys
        // are derived from it, so giving them too would be ambiguous.
        for (const char* k : {"rotor_thrust_min_n", "rotor_thrust_max_n", "drag_to_thrust_m"})
          if (a.has(k))
            fail(c, a.node(k), a.key(k), show(a.node(k)),
                 "no value: with thrust_coefficient_n_s2 (k_F) the rotor thrusts are k_F w^2 and the drag-to-thrust "
                 "ratio is k_M/k_F; set rotor_speed_min_radps / rotor_speed_max_radps / moment_coefficient_nm_s2 instead");
        ap.thrust_coefficient = a.number("thrust_coefficient_n_s2", ap.thrust_coefficient);
        ap.moment_coefficient = a.number("moment_coefficient_nm_s2", ap.moment_coefficient);
        ap.rotor_speed_min_radps = a.number("rotor_speed_min_radps", ap.rotor_speed_min_radps);
        ap.rotor_speed_max_radps = a.number("rotor_speed_max_radps", ap.rotor_speed_max_radps);
        if (ap.rotor_speed_max_radps <= ap.rotor_speed_min_radps)
          fail(c, a.node("rotor_speed_max_radps"), a.key("rotor_speed_max_radps"), num(ap.rotor_speed_max_radps),
               "a speed above rotor_speed_min_radps = " + num(ap.rotor_speed_min_radps));
        ap.derive_from_speed_model();
      } else {
        for (const char* k : {"moment_coefficient_nm_s2", "rotor_speed_min_radps", "rotor_speed_max_radps"})
          if (a.has(k))
            fail(c, a.node(k), a.key(k), show(a.node(k)), "no value without thrust_coefficient_n_s2 (the speed model's k_F)");
        ap.rotor_thrust_min_n = a.number("rotor_thrust_min_n", ap.rotor_thrust_min_n);
        ap.rotor_thrust_max_n = a.number("rotor_thrust_max_n", ap.rotor_thrust_max_n);
        if (ap.rotor_thrust_max_n <= ap.rotor_thrust_min_n)
          fail(c, a.node("rotor_thrust_max_n"), a.key("rotor_thrust_max_n"), num(ap.rotor_thrust_max_n),
               "a thrust above rotor_thrust_min_n");
        ap.drag_to_thrust_m = a.number("drag_to_thrust_m", ap.drag_to_thrust_m);
      }
    }
    if (ap.layout == RotorLayout::table && ap.mode == ActuatorMode::rotors)
      for (std::size_t k = 0; k < 4; ++k)
        for (const char* key : {"thrust_coefficient_n_s2", "moment_coefficient_nm_s2"})
          if ((key[0] == 't' ? ap.rotors[k].thrust_coefficient : ap.rotors[k].moment_coefficient) > 0 && !ap.speed_model())
            fail(c, a.node("rotors")[k][key], a.key("rotors") + "[" + num(k) + "]." + key, show(a.node("rotors")[k][key]),
                 "no value without plant.actuator.thrust_coefficient_n_s2 (the speed model's k_F; the thrust-level "
                 "model's yaw torque per unit thrust is drag_to_thrust_m)");
    if (s.vehicle.aero.enabled && s.vehicle.aero.rotor_terms() && !ap.speed_model())
      fail(c, aero_node["enabled"].IsDefined() ? aero_node["enabled"] : aero_node, "vehicle.aero.enabled", "true",
           "false here, or the speed model (plant.actuator.mode: rotors with thrust_coefficient_n_s2): the rotor terms "
           "(rotor_drag, induced_inflow, translational_lift, flapping_moment) act on the rotor speeds; set those 0 "
           "for parasitic drag alone");
    a.finish();
    p.finish();
    try {
      s.plant_params().validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError(c.where(top.node("plant"), "plant") + ": plant: " + e.what());
    }
    {
      MapReader& a = actuator_reader;
      if (ap.mode == ActuatorMode::rotors && ap.layout == RotorLayout::table) {
        // A rotor table places the rotors itself; the arm length then only describes the vehicle (animate
        // draws it), so it must be the table's: derived when not written, refused when it disagrees.
        double hub = 0.0;
        for (const RotorSpec& r : ap.rotors) hub = std::max(hub, std::hypot(r.position_m.x(), r.position_m.y()));
        if (arm_written) {
          if (std::abs(s.vehicle.arm_length_m - hub) > 1e-6 * hub)
            fail(c, arm_node, "vehicle.arm_length_m", show(arm_node),
                 "the rotor table's hub distance " + num(hub) + " m (the rotors come from " +
                     (a.has("rotors") ? std::string("plant.actuator.rotors") : "the preset's table") +
                     ", which places them; set plant.actuator.layout: x|plus to place them at an arm length)");
        } else if (ap.layout == RotorLayout::table) {
          // The derived arm length must lie in the key's own range, or the scenario.yaml a run writes
          // would not load again.
          const Range& range = field("vehicle.arm_length_m").range;
          if (!range.admits(hub))
            fail(c, a.node("rotors"), "plant.actuator.rotors", a.has("rotors") ? show(a.node("rotors")) : "the preset's table",
                 "rotor hubs whose largest distance from the centre of mass in the xy-plane (" + num(hub) +
                     " m here) is what vehicle.arm_length_m admits: " + range.expected("m"));
          s.vehicle.arm_length_m = hub;
        }
      }
    }
  }
  {
    MapReader i(c, top.node("initial_state"), "initial_state");
    s.initial_state.position_m = i.vector<3>("position_m", Vector3d::Zero());
    s.initial_state.euler_rad = i.vector<3>("euler_rad", Vector3d::Zero());
    // The Euler-angle laws stop at |φ|, |θ| = π/2, and the plant's quaternion can round an angle a hair
    // below it onto it: an initial state must keep 1e-3 rad from the singularity, or the run ends at t = 0.
    if (std::abs(s.initial_state.euler_rad.x()) > std::numbers::pi / 2 - 1e-3 ||
        std::abs(s.initial_state.euler_rad.y()) > std::numbers::pi / 2 - 1e-3)
      fail(c, i.node("euler_rad"), i.key("euler_rad"), show(i.node("euler_rad")),
           "roll and pitch within pi/2 - 0.001 = 1.5697963 rad of level (the Euler angles' singularity)");
    s.initial_state.velocity_mps = i.vector<3>("velocity_mps", Vector3d::Zero());
    s.initial_state.euler_rate_radps = i.vector<3>("euler_rate_radps", Vector3d::Zero());
    i.finish();
  }
  {
    if (!top.has("reference") && c.reference_optional) {
      // A controller for another simulator's loop, every update bringing its own setpoint: no path here.
      s.reference_given = false;
      s.reference.type = ReferenceType::hover;
    } else {
    if (!top.has("reference")) fail(c, root, "reference", "nothing", "a reference with a type");
    MapReader r(c, top.node("reference"), "reference");
    if (!r.has("type")) fail(c, top.node("reference"), "reference.type", "nothing", "one of helix|circle3d|lemniscate|hover|waypoints");
    ReferenceParams& rp = s.reference;
    const std::string type = r.choice("type", "");
    if (type == "lemniscate") r.set_when("reference.type=lemniscate");
    rp.yaw_rad = r.number("yaw_rad", 0.0);
    if (type == "helix" || type == "circle3d") {
      rp.type = type == "helix" ? ReferenceType::helix : ReferenceType::circle3d;
      rp.center_m = r.vector<2>("center_m", Eigen::Vector2d::Zero());
      rp.radius_m = r.number("radius_m", rp.radius_m);
      rp.angular_rate_radps = r.number("angular_rate_radps", rp.angular_rate_radps);
      rp.z0_m = r.number("z0_m", rp.z0_m);
      if (rp.type == ReferenceType::helix) {
        rp.phase_rad = r.number("phase_rad", 0.0);
        rp.climb_rate_mps = r.number("climb_rate_mps", 0.0);
      } else {
        rp.z_amplitude_m = r.number("z_amplitude_m", 0.0);
      }
    } else if (type == "lemniscate") {
      rp.type = ReferenceType::lemniscate;
      rp.center3_m = r.vector<3>("center_m", rp.center3_m);
      rp.amplitude_m = r.vector<2>("amplitude_m", rp.amplitude_m);
      rp.angular_rate_radps = r.number("angular_rate_radps", rp.angular_rate_radps);
    } else if (type == "hover") {
      rp.type = ReferenceType::hover;
      rp.position_m = r.vector<3>("position_m", rp.position_m);
    } else {
      rp.type = ReferenceType::waypoints;
      const YAML::Node pts = r.node("points");
      if (!pts.IsSequence() || pts.size() == 0)
        fail(c, pts, r.key("points"), show(pts), "a list of {t_s, position_m} with at least one point");
      for (std::size_t k = 0; k < pts.size(); ++k) {
        const std::string path = r.key("points") + "[" + num(k) + "]";
        MapReader w(c, pts[k], path);
        Waypoint wp;
        if (!w.has("t_s")) fail(c, pts[k], path + ".t_s", "nothing", "a time [s]");
        wp.t_s = w.number("t_s", 0.0);
        if (k > 0 && !(wp.t_s > rp.points.back().t_s))
          fail(c, w.node("t_s"), path + ".t_s", show(w.node("t_s")),
               "a time after the previous point's " + num(rp.points.back().t_s) + " s");
        if (!w.has("position_m")) fail(c, pts[k], path + ".position_m", "nothing", "a list of 3 numbers [m]");
        wp.position_m = w.vector<3>("position_m", Vector3d::Zero());
        w.finish();
        rp.points.push_back(wp);
      }
    }
    r.finish();
    }
  }
  {
    MapReader ctl(c, top.node("controller"), "controller");
    s.controller = ctl.choice("type", "underactuated_hinf", controller_names());
    c.controller = s.controller;
    // Controllers registered from outside the built-in sections: their generic parameters, with ranges.
    for (const ControllerEntry& entry : registered_controllers()) {
      if (entry.generic.empty()) continue;
      MapReader g(c, ctl.node(entry.name), "controller." + entry.name);
      for (const GenericParam& p : entry.generic) {
        std::ostringstream expected;
        expected << "a finite number " << (p.min_exclusive ? "> " : ">= ") << p.min
                 << (p.max < 1e300 ? ", <= " + num(p.max) : std::string()) << (p.unit.empty() ? "" : " [" + p.unit + "]");
        const double v = g.number(p.key, p.default_value);
        s.extra_params[g.key(p.key)] = v;
      }
      g.finish();
    }
    {
      MapReader cp(c, ctl.node("cascade_pid"), "controller.cascade_pid");
      CascadePidParams& k = s.cascade;
      k.bandwidth_radps = cp.number("bandwidth_radps", k.bandwidth_radps);
      k.max_tilt_rad = cp.number("max_tilt_rad", k.max_tilt_rad);
      k.velocity_integral_limit_mps2 = cp.number("velocity_integral_limit_mps2", k.velocity_integral_limit_mps2);
      k.rate_integral_limit_radps2 = cp.number("rate_integral_limit_radps2", k.rate_integral_limit_radps2);
      k.rate_hz = cp.number("rate_hz", k.rate_hz);
      k.attitude_rate_hz = cp.number("attitude_rate_hz", k.attitude_rate_hz);
      k.position_rate_hz = cp.number("position_rate_hz", k.position_rate_hz);
      // The rate loop's design lag: the motors' time constant when the plant models them.
      const double lag = s.plant.actuator.mode == ActuatorMode::rotors ? s.plant.actuator.motor_time_constant_s : 0.0;
      k.actuator_lag_s = cp.number("actuator_lag_s", lag);
      k.derivative_filter_ratio = cp.number("derivative_filter_ratio", k.derivative_filter_ratio);
      for (const char* key : {"attitude_rate_hz", "position_rate_hz"}) {
        const double rate = std::string(key) == "attitude_rate_hz" ? k.attitude_rate_hz : k.position_rate_hz;
        try {
          whole_ratio(1.0 / rate, 1.0 / k.rate_hz, key);
        } catch (const std::invalid_argument&) {
          fail(c, cp.node(key), cp.key(key), num(rate), "a rate that divides rate_hz = " + num(k.rate_hz));
        }
      }
      cp.finish();
      MapReader g(c, ctl.node("geometric_se3"), "controller.geometric_se3");
      GeometricSe3Params& e = s.se3;
      e.attitude_bandwidth_radps = g.number("attitude_bandwidth_radps", e.attitude_bandwidth_radps);
      e.position_bandwidth_radps = g.number("position_bandwidth_radps", e.position_bandwidth_radps);
      e.integral = g.boolean("integral", e.integral);
      e.integral_limit_n = g.number("integral_limit_n", e.integral_limit_n);
      e.rate_hz = g.number("rate_hz", e.rate_hz);
      g.finish();
    }
    MapReader in(c, ctl.node("inner"), "controller.inner");
    HinfWeights& w = s.inner.weights;
    if (in.has("weights") && in.has("channel_weights"))
      fail(c, in.node("channel_weights"), in.key("channel_weights"), show(in.node("channel_weights")),
           "either controller.inner.weights or controller.inner.channel_weights, not both");
    for (const char* form : {"weights", "channel_weights"}) {
      if (!in.has(form)) continue;
      for (const char* k : {"omega1", "omega2", "omega3", "omega_u", "gamma"})
        if (in.has(k))
          fail(c, in.node(k), in.key(k), show(in.node(k)),
               std::string("either the four omegas (eq. 28) or controller.inner.") + form + ", not both");
    }
    if (in.has("weights")) s.inner.general = read_general_weights(c, in.node("weights"), in.key("weights"));
    if (in.has("channel_weights")) {
      MapReader cw(c, in.node("channel_weights"), in.key("channel_weights"));
      HinfChannelWeights ch;
      for (const char* k : {"omega1", "omega2", "omega3", "omega_u", "gamma"})
        if (!cw.has(k)) fail(c, in.node("channel_weights"), cw.key(k), "nothing", "omega1, omega2, omega3, omega_u ([z, phi, theta, psi] each) and gamma");
      ch.omega1 = cw.vector<4>("omega1", ch.omega1);
      ch.omega2 = cw.vector<4>("omega2", ch.omega2);
      ch.omega3 = cw.vector<4>("omega3", ch.omega3);
      ch.omega_u = cw.vector<4>("omega_u", ch.omega_u);
      ch.gamma = cw.number("gamma", ch.gamma);
      validated_at(c, cw, [&] { ch.validate(); });  // gamma > omega_u on every channel
      try {
        synthesize_hinf(channel_general_weights(ch));
      } catch (const HinfInfeasible& e) {
        throw ConfigError(c.where(in.node("channel_weights"), in.key("channel_weights")) + ": " + in.key("channel_weights") + ": " + e.what());
      }
      cw.finish();
      s.inner.channels = ch;
      s.inner.general = channel_general_weights(ch);
    }
    if (!s.inner.general) {
    w.omega1 = in.number("omega1", w.omega1);
    w.omega2 = in.number("omega2", w.omega2);
    w.omega3 = in.number("omega3", w.omega3);
    w.omega_u = in.number("omega_u", w.omega_u);
    w.gamma = in.number("gamma", w.gamma);
    validated_at(c, in, [&] { w.validate(); });  // gamma > omega_u: the rule lives in HinfWeights::validate
    }
    s.inner.rate_hz = in.number("rate_hz", s.inner.rate_hz);
    in.finish();

    MapReader out(c, ctl.node("outer"), "controller.outer");
    OuterParams& o = s.outer;
    o.dt_s = out.number("dt_s", o.dt_s);
    o.control_horizon_Nu = out.integer("control_horizon_Nu", o.control_horizon_Nu);
    o.horizon_N2 = out.integer("horizon_N2", o.horizon_N2);
    o.Q_diag = out.vector<6>("Q_diag", o.Q_diag);
    o.R_diag = out.vector<2>("R_diag", o.R_diag);
    const std::string term = out.choice("terminal", "dare");
    o.terminal = term == "dare"          ? TerminalWeight::dare
                 : term == "dare_plus_q" ? TerminalWeight::dare_plus_q
                 : term == "none"        ? TerminalWeight::none
                                         : TerminalWeight::Q;
    if (s.controller != "fully_actuated_hinf_mpcxyz") {
      for (const char* k : {"Q_z_diag", "R_z", "thrust_min_n", "thrust_max_n"}) out.refuse_if_present(k);  // naming its reader
    } else {
      s.outer_z.Q_diag = out.vector<3>("Q_z_diag", s.outer_z.Q_diag);
      s.outer_z.R = out.number("R_z", s.outer_z.R);
      if (out.has("thrust_min_n")) s.outer_z.thrust_min_n = out.number("thrust_min_n", 0.0);
      if (out.has("thrust_max_n")) s.outer_z.thrust_max_n = out.number("thrust_max_n", 0.0);
      if (s.outer_z.thrust_min_n && s.outer_z.thrust_max_n && !(*s.outer_z.thrust_min_n < *s.outer_z.thrust_max_n))
        fail(c, out.node("thrust_max_n"), out.key("thrust_max_n"), num(*s.outer_z.thrust_max_n),
             "a thrust > thrust_min_n = " + num(*s.outer_z.thrust_min_n));
    }
    o.max_tilt_rad = out.number("max_tilt_rad", o.max_tilt_rad);
    o.prefilter_bandwidth_radps =
        out.number("prefilter_bandwidth_radps", o.prefilter_bandwidth_radps);
    const std::string tilt = out.choice("tilt_handling", "clamp");
    o.tilt_handling = tilt == "constrained" ? TiltHandling::constrained : TiltHandling::clamp;
    o.prefilter = out.boolean("prefilter", o.prefilter);
    const std::string inversion = out.choice("attitude_inversion", "exact");
    o.attitude_inversion = inversion == "small_angle" ? AttitudeInversion::small_angle : AttitudeInversion::exact;
    o.anti_windup_on_limits = out.choice("anti_windup", "limits") == "limits";
    o.tilt_faces = out.integer("tilt_faces", o.tilt_faces);
    o.max_accel_rate_mps3 = out.number("max_accel_rate_mps3", o.max_accel_rate_mps3);
    o.feedforward_lead_s = out.number("feedforward_lead_s", o.feedforward_lead_s);
    // A key the loop never reads is refused, not accepted without a word: the user meant something else.
    // Except a file's key whose mode a --set switched off (`--set controller.outer.prefilter=false` on a
    // file that gives the prefilter's bandwidth): the file is written for the other mode, the key waits.
    auto no_effect = [&](const char* key, const char* mode, const std::string& because) {
      const std::string k = std::string("controller.outer.") + key, m = std::string("controller.outer.") + mode;
      if (out.has(key) && (c.overridden.count(k) || !c.overridden.count(m)))
        fail(c, out.node(key), out.key(key), show(out.node(key)), "nothing here: " + because);
    };
    if (o.tilt_handling == TiltHandling::clamp)
      for (const char* k : {"tilt_faces", "max_accel_rate_mps3"})
        no_effect(k, "tilt_handling", "it has no effect with tilt_handling: clamp (only the constrained loop reads it); "
                                      "remove it, or set controller.outer.tilt_handling: constrained");
    if (!o.prefilter)
      no_effect("prefilter_bandwidth_radps", "prefilter", "it has no effect with prefilter: false; remove it, or set "
                                                          "controller.outer.prefilter: true");
    validated_at(c, out, [&] { o.validate(); });  // N2 >= Nu and the rest: OuterParams::validate
    try {
      whole_ratio(o.dt_s, 1.0 / s.inner.rate_hz, "dt");
    } catch (const std::invalid_argument&) {
      fail(c, out.node("dt_s"), out.key("dt_s"), num(o.dt_s),
           "a whole multiple of the inner period 1/rate_hz = " + num(1.0 / s.inner.rate_hz) + " s");
    }
    out.finish();
    ctl.finish();
  }
  {
    const YAML::Node ds = top.node("disturbances");
    if (ds.IsDefined() && !ds.IsNull()) {
      if (!ds.IsSequence()) fail(c, ds, "disturbances", show(ds), "a list of disturbances");
      for (std::size_t k = 0; k < ds.size(); ++k)
        s.disturbances.push_back(read_disturbance(c, ds[k], "disturbances[" + num(k) + "]"));
    }
  }
  {
    MapReader sn(c, top.node("sensors"), "sensors");
    SensorModel& m = s.sensors;
    m.position_noise_m = sn.number("position_noise_m", 0.0);
    m.velocity_noise_mps = sn.number("velocity_noise_mps", 0.0);
    m.euler_noise_rad = sn.number("euler_noise_rad", 0.0);
    m.euler_rate_noise_radps = sn.number("euler_rate_noise_radps", 0.0);
    m.delay_s = sn.number("delay_s", 0.0);
    m.seed = static_cast<unsigned long>(sn.integer("seed", 1));
    sn.finish();
  }
  {
    MapReader sim(c, top.node("simulation"), "simulation");
    s.sim_dt_s = sim.number("dt_s", s.sim_dt_s);
    s.log_rate_hz = sim.number("log_rate_hz", s.log_rate_hz);
    s.max_position_error_m = sim.number("max_position_error_m", s.max_position_error_m);
    s.write_mat = sim.boolean("mat", s.write_mat);
    const double controller_rate = controller_entry(s.controller).rate_hz(s);
    try {
      whole_ratio(1.0 / controller_rate, s.sim_dt_s, "dt");
    } catch (const std::invalid_argument&) {
      fail(c, sim.node("dt_s"), sim.key("dt_s"), num(s.sim_dt_s),
           "a step that divides the controller period 1/" + num(controller_rate) + " s");
    }
    try {
      whole_ratio(1.0 / s.log_rate_hz, s.sim_dt_s, "dt");
    } catch (const std::invalid_argument&) {
      fail(c, sim.node("log_rate_hz"), sim.key("log_rate_hz"), num(s.log_rate_hz),
           "a rate whose period is a whole number of simulation steps (dt_s = " + num(s.sim_dt_s) + " s)");
    }
    if (s.sensors.delay_s >= s.duration_s)
      fail(c, top.node("sensors"), "sensors.delay_s", num(s.sensors.delay_s),
           "a delay shorter than the run (duration_s = " + num(s.duration_s) + " s): the controllers would see only the initial state");
    if (s.sensors.delay_s > 0) {
      const double steps = s.sensors.delay_s / s.sim_dt_s;
      if (std::abs(steps - std::round(steps)) > 1e-9 * std::max(1.0, steps) || steps > 1e6)
        fail(c, top.node("sensors"), "sensors.delay_s", num(s.sensors.delay_s),
             "a whole number of simulation steps (dt_s = " + num(s.sim_dt_s) + " s), at most 1e6");
    }
    if (s.duration_s / s.sim_dt_s > 1e8)
      fail(c, top.node("duration_s"), "duration_s", num(s.duration_s), "at most 1e8 simulation steps");
    // A run is at least one step long, and its log holds a row after the first.
    {
      const double steps = s.duration_s / s.sim_dt_s;  // the simulator flies round(steps): refuse what it would change
      if (std::abs(steps - std::round(steps)) > 1e-9 * std::max(1.0, steps) && steps >= 1)
        fail(c, top.node("duration_s"), "duration_s", num(s.duration_s),
             "a whole number of simulation steps (simulation.dt_s = " + num(s.sim_dt_s) + " s), e.g. " +
                 num(std::round(steps) * s.sim_dt_s) + " s");
    }
    if (s.duration_s < s.sim_dt_s * (1 - 1e-12))
      fail(c, top.node("duration_s"), "duration_s", num(s.duration_s),
           "at least one simulation step (simulation.dt_s = " + num(s.sim_dt_s) + " s)");
    if (1.0 / s.log_rate_hz > s.duration_s * (1 + 1e-12))
      fail(c, sim.node("log_rate_hz"), sim.key("log_rate_hz"), num(s.log_rate_hz),
           "a rate of at least one row per run after the first: >= 1/duration_s = " + num(1.0 / s.duration_s) + " Hz");
    sim.finish();
  }
  if (top.has("uncertainty")) {
    MapReader u(c, top.node("uncertainty"), "uncertainty");
    UncertaintySet& us = s.uncertainty;
    const YAML::Node params = u.node("parameters");
    if (!params.IsMap() || params.size() == 0)
      fail(c, params, u.key("parameters"), show(params), "a mapping of parameter: [lo, hi] factors");
    MapReader pr(c, params, u.key("parameters"));
    for (const char* known : kUncertainParameters) pr.allow(known);
    for (const auto& kv : params) {
      const std::string name = kv.first.as<std::string>();
      if (std::find(kUncertainParameters.begin(), kUncertainParameters.end(), name) == kUncertainParameters.end()) continue;
      const Eigen::Vector2d r = pr.vector<2>(name, Eigen::Vector2d::Ones());
      if (!(r[1] >= r[0])) fail(c, pr.node(name), pr.key(name), show(pr.node(name)), "[lo, hi] with lo <= hi");
      us.names.push_back(name);
      us.ranges.emplace_back(r[0], r[1]);
    }
    pr.finish();  // reports any name that is not a known parameter
    // A parameter the chosen plant does not have would be sampled to no effect: refused, with why.
    const ActuatorParams& ap = s.plant.actuator;
    for (const std::string& name : us.names) {
      std::string why;
      if ((name == "motor_time_constant" || name == "drag_to_thrust") && ap.mode == ActuatorMode::wrench)
        why = "the plant is in wrench mode (plant.actuator.mode), which has no motors";
      else if (name == "motor_time_constant" && ap.motor_time_constant_s == 0)
        why = "plant.actuator.motor_time_constant_s is 0: a factor on no lag is no lag";
      else if (name == "drag_to_thrust" && ap.speed_model())
        why = "the datasheet rotor model derives the drag-to-thrust ratio from k_M/k_F; vary them instead";
      else if (name == "cross_inertia" && s.plant.cross_inertia_kgm2.isZero(0))
        why = "plant.cross_inertia_kgm2 is zero: a factor on zero is zero";
      if (!why.empty())
        fail(c, pr.node(name), pr.key(name), show(pr.node(name)), "a parameter that changes this plant; " + why);
    }
    const std::string sampling = u.choice("sampling", "lhs");
    us.sampling = sampling == "vertices" ? Sampling::vertices : sampling == "lhs" ? Sampling::lhs : Sampling::monte_carlo;
    us.samples = u.integer("samples", us.samples);
    us.seed = static_cast<unsigned long>(u.integer("seed", 1));
    u.finish();
    // Whether any sample can fly is checked by the commands that use the plan (check_campaign), once
    // their own options (--samples, --seed, --sampling) have changed it.
  }
  {
    MapReader m(c, top.node("metrics"), "metrics");
    if (m.has("window_s")) {
      const Eigen::Vector2d w = m.vector<2>("window_s", Eigen::Vector2d::Zero());
      if (!(w[1] > w[0]) || w[0] >= s.duration_s)
        fail(c, m.node("window_s"), m.key("window_s"), show(m.node("window_s")),
             "[start, end] with start < end and start < duration_s");
      s.metrics_window_start_s = w[0];
      s.metrics_window_end_s = w[1];
    }
    const std::string ref = m.choice("attitude_reference", "filtered");
    s.metrics_attitude_reference = ref == "unfiltered" ? AttitudeReference::unfiltered : AttitudeReference::filtered;
    s.settle_window_fraction = m.number("settle_window_fraction", s.settle_window_fraction);
    s.settle_tolerance_m = m.number("settle_tolerance_m", s.settle_tolerance_m);
    s.settle_after_disturbance_s = m.number("settle_after_disturbance_s", s.settle_after_disturbance_s);
    m.finish();
  }
  top.finish();
  return s;
}

/// Builds what a run builds from the controller section (the MPC's DARE, the H∞ gains, the reference) so
/// that a design that cannot be built is a configuration error at load, named by its key, in every
/// command alike — not an internal error once a run starts.
void check_design(const Scenario& s, const YAML::Node& root, const Context& c) {
  const YAML::Node ref_node = root.IsMap() && root["reference"].IsDefined() ? root["reference"] : root;
  std::shared_ptr<const Reference> reference;
  try {
    reference = make_reference(s.reference);
  } catch (const std::invalid_argument& e) {
    // "reference.points[3].t_s = 2: expected ...": the key the message starts with.
    const std::string what = e.what();
    const std::string key = what.rfind("reference", 0) == 0 ? what.substr(0, what.find_first_of(" :")) : "reference";
    throw ConfigError(c.where(ref_node, key) + ": " + what);
  }
  // The reference is flown and scored over the whole run: its position and first four derivatives must
  // be finite there, or a run would be scored against NaN (written as zeros). Sampled at up to 2000
  // evenly spaced times, both ends and, for waypoints, the middle of every segment (where a badly spaced
  // spline rings); each sample is a few multiplications.
  {
    const long n = std::clamp<long>(std::lround(s.duration_s / s.sim_dt_s), 1, 2000);
    std::vector<double> times;
    times.reserve(static_cast<std::size_t>(n) + 1 + s.reference.points.size());
    for (long k = 0; k <= n; ++k) times.push_back(s.duration_s * static_cast<double>(k) / static_cast<double>(n));
    if (s.reference.type == ReferenceType::waypoints)
      for (std::size_t i = 0; i + 1 < s.reference.points.size(); ++i)
        times.push_back(0.5 * (s.reference.points[i].t_s + s.reference.points[i + 1].t_s));
    static const char* kOrder[] = {"position", "velocity", "acceleration", "jerk", "snap"};
    for (const double t : times) {
      const ReferenceSample r = reference->sample(t);
      // A waypoint spline through badly spaced points stays finite but rings far outside any path
      // (10^23 m between points 1 m apart): its position must stay within the declared range.
      if (r.position[0].allFinite() && r.position[0].cwiseAbs().maxCoeff() > kMaxPositionM)
        throw ConfigError(c.where(ref_node, "reference") + ": reference: its position at t = " + num(t) + " s is " +
                          num(r.position[0].cwiseAbs().maxCoeff()) + " m from the origin; expected a path within " +
                          num(kMaxPositionM) + " m (waypoints this close in time to a distant point make the spline ring: "
                          "space them further apart)");
      for (int d = 0; d < 5; ++d) {
        if (r.position[d].allFinite() && std::isfinite(r.yaw[d]) && r.position[d].cwiseAbs().maxCoeff() < 1e150) continue;
        throw ConfigError(c.where(ref_node, "reference") + ": reference: its " + kOrder[d] + " at t = " + num(t) +
                          " s is not finite (or beyond 1e150); expected a path whose position and first four "
                          "derivatives stay finite over the run: lower angular_rate_radps, radius_m or amplitude_m, "
                          "or space the waypoints further apart");
      }
    }
  }
  std::string key = "controller";
  try {
    (void)make_controller(s);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    if (what.find("dare") != std::string::npos) key = "controller.outer";
    else if (what.find("care") != std::string::npos || what.find("hinf") != std::string::npos) key = "controller.inner";
    const YAML::Node n = root.IsMap() && root["controller"].IsDefined() ? root["controller"] : root;
    throw ConfigError(c.where(n, key) + ": " + key + ": the controller cannot be built from these settings: " + what);
  }
  // A design that builds may still have no solution: gains that overflow (ω1 = 1e-80), a pole that is not
  // finite. Its controller would reject every update; refuse it here, as `gains` reports it.
  if (const auto& entry = controller_entry(s.controller); entry.gains) {
    const GainsReport g = entry.gains(s);
    const std::string why = !g.no_solution.empty() ? g.no_solution : beyond_arithmetic(g, entry.unit_roundoff);
    if (!why.empty()) {
      const YAML::Node n = root.IsMap() && root["controller"].IsDefined() ? root["controller"] : root;
      throw ConfigError(c.where(n, g.key) + ": " + g.key + ": the design has no solution for these settings: " + why);
    }
  }
}

Scenario load(YAML::Node root, Context& c, const std::vector<std::string>& overrides) {
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  check_tree(root, "", [&](const YAML::Node& n) { return c.where(n, ""); });
  // The controller the file was written for (before --set): its sections stay valid under a switch.
  if (root.IsMap() && root["controller"].IsMap() && root["controller"]["type"].IsScalar())
    c.file_controller = root["controller"]["type"].Scalar();
  else
    c.file_controller = "underactuated_hinf";
  // The nodes an alias shares with its anchor (yaml-cpp shares one node between them): an override
  // below either place must change that place only, so the shared node is copied there first.
  std::set<long> aliased;
  if (!overrides.empty()) {  // only an override can write through an alias
    std::map<long, int> seen;
    std::function<void(const YAML::Node&)> walk = [&](const YAML::Node& n) {
      if (n.Mark().pos >= 0 && ++seen[n.Mark().pos] > 1) {
        aliased.insert(n.Mark().pos);
        return;  // its children were counted the first time
      }
      if (n.IsMap())
        for (const auto& kv : n) walk(kv.second);
      else if (n.IsSequence())
        for (const auto& e : n) walk(e);
    };
    walk(root);
  }
  for (const std::string& o : overrides) apply_override(root, o, c, aliased);
  try {
    Scenario s = read_scenario(root, c);
    check_design(s, root, c);
    return s;
  } catch (const YAML::Exception& e) {
    // A value of a shape no reader expected (e.g. a mapping used as a key): still the file's fault.
    std::ostringstream os;
    os << c.file;
    if (e.mark.line >= 0) os << ":" << e.mark.line + 1 << ":" << e.mark.column + 1;
    os << ": invalid scenario: " << e.msg;
    throw ConfigError(os.str());
  }
}

/// Line and column (1-based) of byte `at` of `text`.
std::string position(const std::string& text, std::size_t at) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < at && i < text.size(); ++i) {
    if (text[i] == '\n') ++line, col = 1;
    else ++col;
  }
  return num(line) + ":" + num(col);
}

/// The offset of the first byte that is not part of well-formed UTF-8, or npos.
std::size_t first_invalid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    std::size_t len = c < 0x80 ? 1 : c >= 0xc2 && c < 0xe0 ? 2 : c >= 0xe0 && c < 0xf0 ? 3 : c >= 0xf0 && c < 0xf5 ? 4 : 0;
    if (len == 0 || i + len > s.size()) return i;
    for (std::size_t k = 1; k < len; ++k)
      if ((static_cast<unsigned char>(s[i + k]) & 0xc0) != 0x80) return i;
    i += len;
  }
  return std::string::npos;
}

}  // namespace

void check_campaign(const Scenario& s) {
  if (s.uncertainty.empty()) return;
  if (const auto why = no_sample_flies(s, s.uncertainty, draw_samples(s.uncertainty)))
    throw ConfigError(s.source_file + ": uncertainty: " + *why);
}

bool valid_scenario_name(const std::string& name) {
  if (name.empty() || name.size() > 100 || !std::isalnum(static_cast<unsigned char>(name[0]))) return false;
  for (char ch : name) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (!(u < 0x80 && (std::isalnum(u) || ch == '.' || ch == '_' || ch == '-'))) return false;
  }
  return true;
}

Scenario load_scenario_text(const std::string& text, const std::string& label,
                            const std::vector<std::string>& overrides, bool every_controller, bool reference_optional) {
  Context c;
  c.file = label;
  c.every_controller = every_controller;
  c.reference_optional = reference_optional;
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw ConfigError(label + ":" + position(text, nul) + ": a NUL byte; a scenario is YAML text, not binary data");
  if (const auto bad = first_invalid_utf8(text); bad != std::string::npos)
    throw ConfigError(label + ":" + position(text, bad) + ": a byte that is not UTF-8; save the file as UTF-8 text");
  YAML::Node root;
  try {
    int line = -1;
    if (has_second_document(text, line, label))
      throw ConfigError(label + (line >= 0 ? ":" + num(line + 1) : std::string()) +
                        ": a second YAML document (after ---); a scenario file holds exactly one");
    root = YAML::Load(text);
    check_quotes(root, text, label);
  } catch (const YAML::DeepRecursion& e) {
    std::ostringstream os;
    os << label << ":" << e.mark.line + 1 << ":" << e.mark.column + 1 << ": malformed YAML: nested deeper than the parser's limit of "
       << e.depth() << " levels; a scenario nests at most 5";
    throw ConfigError(os.str());
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << label << ":" << e.mark.line + 1 << ":" << e.mark.column + 1 << ": malformed YAML: " << e.msg;
    throw ConfigError(os.str());
  }
  return load(root, c, overrides);
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides, bool every_controller,
                       bool reference_optional) {
  std::string text;
  try {
    text = read_file(path, kMaxScenarioBytes);
  } catch (const std::runtime_error& e) {
    throw ConfigError(std::string(e.what()) + " (the scenario file)");
  }
  return load_scenario_text(text, path, overrides, every_controller, reference_optional);
}

}  // namespace quadtrack

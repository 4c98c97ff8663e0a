#include "io/yaml_reader.hpp"

#include <yaml-cpp/depthguard.h>

#include <algorithm>
#include <cctype>
#include <string_view>

namespace quadtrack::yaml_reading {

std::string printable(const std::string& s, std::size_t max) {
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

std::string dotted(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '[') out += '.';
    else if (c != ']') out += c;
  }
  return out;
}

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

void check_quotes(const YAML::Node& n, const std::string& text, const std::string& label,
                  std::unordered_set<long>* seen) {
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
  // Every key is letters, digits and underscores: a segment of a mapping with anything else is refused
  // below, as the --set's, rather than read as a key the file lacks. The messages' spelling of a list entry, points[1],
  // is not the key's (a --set gives the index as a segment of its own): said so, with the key it means.
  const auto word = [](const std::string& p) {
    return !p.empty() && std::all_of(p.begin(), p.end(), [](unsigned char ch) { return std::isalnum(ch) || ch == '_'; });
  };
  // Whether p is name[i][j]..., the messages' spelling of a list entry (dotted() gives the key's).
  const auto indexed = [&](const std::string& p) {
    const std::size_t open = p.find('[');
    if (open == std::string::npos || !word(p.substr(0, open))) return false;
    for (std::size_t at = open; at < p.size();) {
      const std::size_t close = p.find(']', at);
      if (p[at] != '[' || close == std::string::npos || close == at + 1) return false;
      for (std::size_t k = at + 1; k < close; ++k)
        if (!std::isdigit(static_cast<unsigned char>(p[k]))) return false;
      at = close + 1;
    }
    return true;
  };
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
    if (!word(p)) {  // a key in a mapping: its spelling as a list entry, or no key at all
      if (indexed(p) && std::all_of(parts.begin(), parts.end(), [&](const std::string& q) { return word(q) || indexed(q); }))
        throw ConfigError(shown + ": a --set gives a list entry's index as a dotted segment: " + printable(dotted(key)) + "=" +
                          printable(text, 60));
      throw ConfigError(shown + ": '" + printable(p) + "' is not a key: keys are letters, digits and underscores, and a "
                        "list entry's index is a dotted segment of its own (e.g. disturbances.0.t_s)");
    }
    const bool present = cur.IsMap() && cur[p].IsDefined();
    if (last && present && !c.overridden.count(key)) c.replaced.insert(key);  // the file's, not an earlier --set's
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

std::string position(const std::string& text, std::size_t at) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < at && i < text.size(); ++i) {
    if (text[i] == '\n') ++line, col = 1;
    else ++col;
  }
  return num(line) + ":" + num(col);
}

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

}  // namespace quadtrack::yaml_reading

#pragma once
// The scenario schema, declared once: every key a scenario may hold, with its unit, default, accepted
// range (a predicate the loader checks, not prose) and meaning, and the cross-field rules beside them.
//
// The anchor is Drake's name-value-pair style: a config lists its fields once, and everything that reads,
// writes or documents the config is driven by that list. Here each declaration carries its binding to
// the Scenario field, and one walk of the YAML reader (io/scenario_loader.cpp) reads every bound key with
// the declaration's range and "expected ..." message, one walk of the writer (io/scenario_writer.cpp)
// writes it; `quadtrack schema` and docs/scenario.md's key tables print these declarations; the Python layer
// checks its arguments against them; and a test loads, writes and reloads every declared key.
#include <functional>
#include <limits>
#include <string>
#include <variant>
#include <vector>

namespace quadtrack {

/// What values a key accepts. For numbers, the closed or open interval [lo, hi] on each entry of a
/// scalar (count 0) or a list of `count` numbers; NaN and infinities are never accepted.
struct Range {
  enum class Kind { number, integer, boolean, choice, text, section };
  Kind kind = Kind::number;
  double lo = -std::numeric_limits<double>::max(), hi = std::numeric_limits<double>::max();
  bool lo_open = false, hi_open = false;
  int count = 0;                     ///< number: 0 a scalar, N a list of N numbers
  std::vector<std::string> choices;  ///< choice: the accepted words
  std::string shape;                 ///< section: the shape of a nested value, for the tables only

  bool admits(double v) const;                     ///< finite and inside the interval (integer: whole)
  bool admits(const std::string& word) const;      ///< choice: one of the words
  std::string table() const;                       ///< "> 0", "[1, 200]", "(0, 1.5708)", "a|b"
  std::string expected(const std::string& unit) const;  ///< "a finite number > 0 [kg]", for messages
};

/// Factories for the usual ranges.
Range number_any();                                  ///< any finite number
Range number_gt(double lo, double hi = std::numeric_limits<double>::max());   ///< (lo, hi]
Range number_ge(double lo, double hi = std::numeric_limits<double>::max());   ///< [lo, hi]
Range number_open(double lo, double hi);             ///< (lo, hi)
Range number_in(double lo, double hi);               ///< [lo, hi]
Range integer_in(double lo, double hi);
Range boolean_range();
Range choice_of(std::vector<std::string> words);
Range text_range();
Range section(std::string shape);
Range list_of(int count, Range each);

struct Scenario;

/// How a declared key reaches its field of Scenario: the loader's walk sets it, the writer's walk gets it.
/// A key without `get` is a section the walks enter (`nested`), or one its section's own code reads and
/// writes (a list, the rotor table, the general weights, the preset).
struct Binding {
  /// A value as the walks carry it: a number (an integer key's too), a flag, a word or a string, or a
  /// list of the declared count of numbers.
  using Value = std::variant<double, bool, std::string, std::vector<double>>;
  using Rule = std::function<bool(const Scenario&)>;

  std::function<Value(const Scenario&)> get;
  std::function<void(Scenario&, const Value&)> set;
  bool nested = false;  ///< a section whose keys the walks visit
  bool flow = false;    ///< a nested section written on one line ({xy: 0, xz: 0, yz: 0})
  /// A cross-field rule: the key means something only when this holds (an actuator mode, a reference
  /// type, a controller). Otherwise it is not read (given, it is refused naming its reader, or reported
  /// unknown) and not written. The loader asks it of the scenario as read so far: of keys declared above.
  Rule applies;
  /// Written only when this holds as well (a default left out of scenario.yaml); read whenever it applies.
  Rule written;
  /// The sibling this key follows in scenario.yaml when that is not the key declared before it (the
  /// written order is older than the schema, and scenarios hash by their written text).
  std::string written_after;

  bool bound() const { return static_cast<bool>(get); }
  Binding only_if(Rule r) const;
  Binding written_if(Rule r) const;
  Binding after(std::string sibling) const;
};

struct Field {
  std::string key;           ///< dotted from the top level; list entries as `disturbances[].t_s`
  std::string unit;          ///< SI unit, "" when dimensionless
  std::string default_text;  ///< the default as the tables print it
  Range range;
  std::string description;
  /// Controllers that read the key (empty: every scenario). A key of another controller is refused.
  std::vector<std::string> owners;
  /// The condition under which this declaration applies ("reference.type=lemniscate"), for a key whose
  /// range depends on another key's value; "" for the usual single declaration.
  std::string when;
  /// A value in range that differs from the default, as YAML (the round-trip test sets it); "" when
  /// the test derives one from the range.
  std::string example;
  Binding bind = {};  ///< where the value lives in Scenario (experiments/schema.cpp builds them)
};

/// A rule that ties keys together, checked by the loader after every key is read.
struct CrossFieldRule {
  std::vector<std::string> keys;
  std::string rule;  ///< as the docs and messages state it
};

/// Every declared key, in the order of docs/scenario.md's table.
const std::vector<Field>& scenario_fields();
/// The declaration of `key` (with `when`, the one for that condition); throws std::logic_error for a key
/// that is not declared: a reader asking for one is a bug the tests catch.
const Field& field(const std::string& key, const std::string& when = "");
/// Whether `key` is declared (under any condition).
bool declared(const std::string& key);
/// Declares the parameters of a controller registered from outside (register_controller calls it).
void declare_fields(const std::vector<Field>& fields);

const std::vector<CrossFieldRule>& cross_field_rules();

/// The keys directly below `section` ("" for the top level, "plant.actuator"), each once (its first
/// declaration): in declared order, or in the order scenario.yaml writes them (`written_after`).
std::vector<const Field*> section_fields(const std::string& section, bool written_order = false);
/// The declaration of `any`'s key that holds for `s`: the one whose `when` holds, else the unconditional one.
const Field& active_declaration(const Field& any, const Scenario& s);
/// Whether a declaration's cross-field rule lets it apply to `s` (true without one).
bool applies(const Field& f, const Scenario& s);

/// Whether a key is listed in its controller's table rather than in the schema's (controller.SECTION.KEY).
bool in_controller_table(const Field& f);

/// The declarations as docs/scenario.md's tables (`quadtrack schema --markdown`) and as JSON.
std::string schema_markdown();
std::string schema_json_text();
/// Text for a Markdown table cell: every '|' escaped.
std::string markdown_cell(const std::string& text);

/// Physical limits shared by several keys (they keep every derived quantity finite; docs/… state why).
inline constexpr double kMaxPositionM = 1e6;      ///< |positions| and distances: 1000 km
inline constexpr double kMaxRateRadps = 1e3;      ///< |angular rates| of references
inline constexpr double kMaxAngleRad = 1e3;       ///< |yaws| of references: the constant, the swing, the waypoints' spline
inline constexpr double kMaxForceN = 1e6;         ///< |disturbance forces| and moments
inline constexpr double kMaxSpeedMps = 1e4;

}  // namespace quadtrack

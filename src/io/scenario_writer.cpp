#include "io/scenario_writer.hpp"

#include "experiments/controllers.hpp"
#include "experiments/schema.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <type_traits>

#include <yaml-cpp/yaml.h>

namespace quadtrack {

namespace {

/// yaml-cpp's emitter with every double written as the shortest decimal that reads back to the same
/// double (std::to_chars: 0.74, not 0.73999999999999999 as a fixed 17 digits give), so scenario.yaml
/// shows the numbers as a person wrote them and still round-trips exactly. Everything else passes
/// through unchanged.
class ShortestEmitter {
 public:
  template <class T>
  ShortestEmitter& operator<<(const T& v) {
    if constexpr (std::is_floating_point_v<T>) {
      const double d = static_cast<double>(v);
      if (std::isfinite(d)) {
        char buf[32];
        const auto r = std::to_chars(buf, buf + sizeof buf, d);
        std::string text(buf, r.ptr);
        // YAML 1.1 readers (PyYAML's safe_load) take an exponent form as a float only with a dot in its
        // mantissa: 6e-05 would come back a string there, 6.0e-05 is a float in both 1.1 and 1.2.
        if (const auto e = text.find('e'); e != std::string::npos && text.find('.') == std::string::npos)
          text.insert(e, ".0");
        e_ << text;
        return *this;
      }
    }
    e_ << v;
    return *this;
  }
  const char* c_str() const { return e_.c_str(); }
  void SetDoublePrecision(int n) { e_.SetDoublePrecision(n); }

 private:
  YAML::Emitter e_;
};

template <class E, class V>
void seq(E& e, const V& v) {
  e << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < v.size(); ++i) e << v[i];
  e << YAML::EndSeq;
}

const char* name(DisturbanceType t) {
  switch (t) {
    case DisturbanceType::step: return "step";
    case DisturbanceType::ramp: return "ramp";
    case DisturbanceType::pulse: return "pulse";
    case DisturbanceType::one_minus_cosine: return "one_minus_cosine";
    case DisturbanceType::dryden: return "dryden";
  }
  return "?";
}

/// A key's value as its declaration says: an integer key's number as an integer.
void emit(ShortestEmitter& e, const Binding::Value& v, const Range& range) {
  if (const double* d = std::get_if<double>(&v)) {
    if (range.kind == Range::Kind::integer) e << static_cast<long long>(*d);
    else e << *d;
  } else if (const bool* b = std::get_if<bool>(&v)) {
    e << *b;
  } else if (const std::string* w = std::get_if<std::string>(&v)) {
    e << *w;
  } else {
    const std::vector<double>& l = std::get<std::vector<double>>(v);
    e << YAML::Flow << YAML::BeginSeq;
    for (double x : l) e << x;
    e << YAML::EndSeq;
  }
}

/// The value of a key its section's own code writes (a list, the rotor table, the general weights).
using Writer = std::function<void(ShortestEmitter&, const Scenario&)>;

/// Writes every declared key below `section` that applies to `s` (and is not left out as a default), in
/// scenario.yaml's order, through its binding; a nested section in turn; a key with a writer of its own
/// through that. A key of another controller's is left out: the loader refuses it.
void write_section(ShortestEmitter& e, const Scenario& s, const std::string& section, const std::map<std::string, Writer>& own) {
  for (const Field* first : section_fields(section, true)) {
    const Field& f = active_declaration(*first, s);
    if (!f.owners.empty() && std::find(f.owners.begin(), f.owners.end(), s.controller) == f.owners.end()) continue;
    if (!applies(f, s) || (f.bind.written && !f.bind.written(s))) continue;
    const auto it = own.find(f.key);
    if (it == own.end() && !f.bind.nested && !f.bind.bound()) continue;  // read and written with its section
    e << YAML::Key << f.key.substr(section.empty() ? 0 : section.size() + 1) << YAML::Value;
    if (it != own.end()) {
      it->second(e, s);
    } else if (f.bind.nested) {
      if (f.bind.flow) e << YAML::Flow;
      e << YAML::BeginMap;
      write_section(e, s, f.key, own);
      e << YAML::EndMap;
    } else {
      emit(e, f.bind.get(s), f.range);
    }
  }
}

void write_rotors(ShortestEmitter& e, const Scenario& s) {
  e << YAML::BeginSeq;
  for (const RotorSpec& r : s.plant.actuator.rotors) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "position_m" << YAML::Value;
    seq(e, r.position_m);
    e << YAML::Key << "direction" << YAML::Value << r.direction;
    if (r.thrust_coefficient > 0) e << YAML::Key << "thrust_coefficient_n_s2" << YAML::Value << r.thrust_coefficient;
    if (r.moment_coefficient > 0) e << YAML::Key << "moment_coefficient_nm_s2" << YAML::Value << r.moment_coefficient;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
}

void write_general_weights(ShortestEmitter& e, const Scenario& s) {
  const HinfGeneralWeights& g = *s.inner.general;
  auto matrix = [&](const char* key, const auto& m) {
    e << YAML::Key << key << YAML::Value << YAML::BeginSeq;
    for (int i = 0; i < m.rows(); ++i) {
      e << YAML::Flow << YAML::BeginSeq;
      for (int j = 0; j < m.cols(); ++j) e << m(i, j);
      e << YAML::EndSeq;
    }
    e << YAML::EndSeq;
  };
  e << YAML::BeginMap;
  matrix("Q", g.Q);
  matrix("S", g.S);
  matrix("R", g.R);
  e << YAML::Key << "gamma" << YAML::Value << g.gamma;
  e << YAML::EndMap;
}

void write_disturbances(ShortestEmitter& e, const Scenario& s) {
  e << YAML::BeginSeq;
  for (const Disturbance& d : s.disturbances) {
    e << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "type" << YAML::Value << name(d.type);
    e << YAML::Key << "t_s" << YAML::Value << d.t_s;
    if (d.type != DisturbanceType::step) e << YAML::Key << "duration_s" << YAML::Value << d.duration_s;
    if (d.type == DisturbanceType::dryden) {
      e << YAML::Key << "airspeed_mps" << YAML::Value << d.airspeed_mps;
      e << YAML::Key << "altitude_m" << YAML::Value << d.altitude_m;
      e << YAML::Key << "wind_speed_20ft_mps" << YAML::Value << d.wind_speed_20ft_mps;
      e << YAML::Key << "seed" << YAML::Value << d.seed;
    } else {
      e << YAML::Key << "force_n" << YAML::Value;
      seq(e, d.force_n);
      e << YAML::Key << "moment_nm" << YAML::Value;
      seq(e, d.moment_nm);
    }
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
}

}  // namespace

std::string scenario_to_yaml(const Scenario& s) {
  std::map<std::string, Writer> own;
  own["plant.inertia_scale"] = [](ShortestEmitter& e, const Scenario& s) {  // one factor when the axes agree
    if ((s.plant.inertia_scale.array() == s.plant.inertia_scale[0]).all()) e << s.plant.inertia_scale[0];
    else seq(e, s.plant.inertia_scale);
  };
  own["plant.actuator.rotors"] = write_rotors;
  own["reference.points"] = [](ShortestEmitter& e, const Scenario& s) {
    e << YAML::BeginSeq;
    for (const Waypoint& w : s.reference.points) {
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "t_s" << YAML::Value << w.t_s << YAML::Key << "position_m" << YAML::Value;
      seq(e, w.position_m);
      if (s.reference.points_yaw_given) e << YAML::Key << "yaw_rad" << YAML::Value << w.yaw_rad;
      e << YAML::EndMap;
    }
    e << YAML::EndSeq;
  };
  own["controller"] = [&](ShortestEmitter& e, const Scenario& s) {
    e << YAML::BeginMap;
    write_section(e, s, "controller", own);
    for (const ControllerEntry& entry : registered_controllers()) {  // registered controllers' own sections
      if (entry.generic.empty() || entry.name != s.controller) continue;
      e << YAML::Key << entry.name << YAML::Value << YAML::BeginMap;
      for (const GenericParam& p : entry.generic) {
        const auto it = s.extra_params.find("controller." + entry.name + "." + p.key);
        e << YAML::Key << p.key << YAML::Value << (it != s.extra_params.end() ? it->second : p.default_value);
      }
      e << YAML::EndMap;
    }
    e << YAML::EndMap;
  };
  own["controller.inner.weights"] = write_general_weights;
  own["disturbances"] = write_disturbances;
  own["uncertainty.parameters"] = [](ShortestEmitter& e, const Scenario& s) {
    const UncertaintySet& u = s.uncertainty;
    e << YAML::BeginMap;
    for (std::size_t i = 0; i < u.names.size(); ++i)
      e << YAML::Key << u.names[i] << YAML::Value << YAML::Flow << YAML::BeginSeq << u.ranges[i].first << u.ranges[i].second
        << YAML::EndSeq;
    e << YAML::EndMap;
  };
  ShortestEmitter e;
  e << YAML::BeginMap;
  write_section(e, s, "", own);
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace quadtrack

#include "experiments/sensitivity.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>
#include <sstream>

#include "experiments/report_data.hpp"
#include "experiments/runner.hpp"
#include "trajectory/reference.hpp"

namespace quadtrack {

using nlohmann::json;

namespace {

std::string vec3(const Vector3d& v) {
  std::ostringstream os;
  os.precision(12);
  os << "[" << v.x() << "," << v.y() << "," << v.z() << "]";
  return os.str();
}

/// `a` then `b`, less the overrides the result makes ineffective: the loader refuses a key that has no
/// effect (the prefilter's bandwidth with the prefilter off), and a combination of hypotheses (H2 + H7,
/// a choice of bandwidth under H8) would otherwise give one. The combination is then the scenario without
/// it: the same flight, and the same scenario identity, so the tally counts it once.
std::vector<std::string> joined(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  bool prefilter_off = false;
  for (const std::string& s : a)
    if (s.rfind("controller.outer.prefilter=", 0) == 0) prefilter_off = s == "controller.outer.prefilter=false";
  if (prefilter_off)
    a.erase(std::remove_if(a.begin(), a.end(),
                           [](const std::string& s) { return s.rfind("controller.outer.prefilter_bandwidth_radps=", 0) == 0; }),
            a.end());
  return a;
}

Overrides joined(const Overrides& a, const Overrides& b) {
  return {joined(a.circle, b.circle), joined(a.baseline, b.baseline), joined(a.helix, b.helix)};
}

/// Both circle files and both helix files get `sets`.
Overrides everywhere(const std::vector<std::string>& sets) { return {sets, {}, sets}; }

json sets_json(const Overrides& o) { return {{"circle", o.circle}, {"baseline", o.baseline}, {"helix", o.helix}}; }

json arr(const std::array<double, 6>& a) { return json(std::vector<double>(a.begin(), a.end())); }

std::array<double, 6> paper_ratios() {
  std::array<double, 6> p{};
  for (int i = 0; i < 6; ++i) p[i] = kPaperTable2Baseline[i] / kPaperTable2Proposed[i];
  return p;
}

/// Table 2's verdict of a ratio: the proposed structure better, similar, or worse (kTable2RatioBand).
std::string verdict(double r) {
  if (r > 1 + kTable2RatioBand) return "better";
  if (std::abs(r - 1) <= kTable2RatioBand) return "similar";
  return "worse";
}

constexpr std::array<const char*, 5> kClaimKeys{"tracking", "xy_integral", "z_offset", "angle_offsets", "compensation"};
/// A claim that fails by less than this relative margin is a near miss: the page prints by how much.
constexpr double kNearMissBand = 0.2;

/// One configuration's runs and verdicts. Circle runs keep no record; the helix runs keep the full-rate
/// record that helix_data() looks into, and are dropped before the next configuration.
json evaluate(const SensitivityFiles& f, const ScenarioSource& load, const ScenarioIdentity& identity,
              const std::vector<std::string>& user, const Overrides& o, int threads, bool with_helix) {
  const Scenario p40 = load(f.proposed, joined(user, o.circle));
  const Scenario b40 = load(f.baseline, joined(joined(user, o.circle), o.baseline));
  const std::vector<RunOutput> c =
      run_scenarios({p40, b40, nominal_plant(p40), nominal_plant(b40)}, threads, Record::none);
  const ComparisonCase plus40{"+40 %", &c[0], &c[1]}, nominal{"nominal", &c[2], &c[3]};
  json j;
  bool ok = true;
  for (const RunOutput& r : c) ok = ok && r.sim.status.code == ExitCode::ok;
  j["circle_ok"] = ok;
  // The four runs' outcome in metrics.hpp's words: the first failure; else the unsettled run with the
  // largest error; else "settling not observed" if any was not observed; else "settled".
  const RunOutput* worst = nullptr;
  auto rank = [](const RunOutput& r) {
    return r.sim.status.code != ExitCode::ok ? 3 : r.settling.settled ? 0 : !r.settling.observed ? 1 : 2;
  };
  for (const RunOutput& r : c)
    if (!worst || rank(r) > rank(*worst) ||
        (rank(r) == 2 && rank(*worst) == 2 && r.settling.max_position_error_m > worst->settling.max_position_error_m))
      worst = &r;
  j["circle_settled"] = rank(*worst) == 0;
  j["circle_outcome"] = outcome_words(worst->sim.status, worst->settling);
  j["circle_max_error_m"] = worst->settling.max_position_error_m;
  // What the circle comparison flies, resolved: two configurations with the same identity fly the same runs.
  j["circle_identity"] = identity ? identity(p40) + identity(b40) : "";
  const std::array<double, 6> r = ise_ratios(plus40), rn = ise_ratios(nominal);
  j["ratio"] = arr(r);
  j["ratio_nominal"] = arr(rn);
  j["proposed_ise"] = arr(c[0].metrics.ise);
  j["baseline_ise"] = arr(c[1].metrics.ise);
  const std::array<double, 6> paper = paper_ratios();
  std::vector<std::string> v;
  std::vector<bool> agrees;
  bool nominal_similar = ok;
  for (int i = 0; i < 6; ++i) {
    v.push_back(ok ? verdict(r[i]) : "failed");
    agrees.push_back(ok && v.back() == verdict(paper[i]));
    nominal_similar = nominal_similar && std::abs(rn[i] - 1) <= kTable2RatioBand;
  }
  j["verdict"] = v;
  j["table2_agrees"] = agrees;
  j["nominal_similar"] = nominal_similar;
  if (with_helix) {
    const Scenario on = load(f.helix, joined(user, o.helix));
    const Scenario off = load(f.helix_off, joined(user, o.helix));
    const std::vector<RunOutput> h = run_scenarios({on, off}, threads, Record::full_rate);
    const json hd = helix_data(h[0], h[1]);
    const bool hok = h[0].sim.status.code == ExitCode::ok && h[1].sim.status.code == ExitCode::ok;
    j["helix_ok"] = hok;
    // The helix's outcome: ω3 = 9's (the ω3 = 0 run keeps offsets by design: claims (c)–(e)). Its claims
    // count only where it settled.
    j["helix_settled"] = tracks(h[0]) && h[1].sim.status.code == ExitCode::ok;
    j["helix_outcome"] = h[1].sim.status.code != ExitCode::ok ? outcome(h[1]) : outcome(h[0]);
    j["helix_max_error_m"] = h[0].settling.max_position_error_m;
    j["helix_identity"] = identity ? identity(on) + identity(off) : "";
    j["helix_ise"] = arr(h[0].metrics.ise);
    std::vector<bool> claims;
    std::vector<double> margins;  // report_data's relative margin of each claim (negative: misses by it)
    for (const char* k : kClaimKeys) {
      claims.push_back(hok && hd["claims"][k]["agrees"].get<bool>());
      margins.push_back(hd["claims"][k]["margin"].get<double>());
    }
    j["claims"] = claims;
    j["claim_margins"] = margins;
  }
  j["ok"] = ok && (!with_helix || j["helix_ok"].get<bool>());
  return j;
}

double log_distance(const json& a, const json& b, int i) {
  return std::abs(std::log(a[i].get<double>() / b[i].get<double>()));
}

}  // namespace

std::vector<OpenSetting> open_settings(const Scenario& circle, const Scenario& helix) {
  std::vector<OpenSetting> s;
  s.push_back({"prefilter bandwidth", "controller.outer.prefilter_bandwidth_radps", "10 rad/s",
               "2/ω, the time to about 60 % of a step, from one to four MPC periods (Δt = 0.1 s)",
               {{"5 rad/s", everywhere({"controller.outer.prefilter_bandwidth_radps=5"})},
                {"20 rad/s", everywhere({"controller.outer.prefilter_bandwidth_radps=20"})}}});
  s.push_back({"MPC terminal weight", "controller.outer.terminal", "dare (total X)",
               "the paper says only that P comes from the DARE and P ≥ 0; each reading of that is flown",
               {{"dare_plus_q (total Q + X)", everywhere({"controller.outer.terminal=dare_plus_q"})},
                {"Q (total 2Q)", everywhere({"controller.outer.terminal=Q"})},
                {"none (total Q)", everywhere({"controller.outer.terminal=none"})}}});
  s.push_back({"actuator limits", "plant.actuator.thrust_max_n, plant.actuator.torque_max_nm", "20 N, 2 N·m",
               "the paper saturates its inputs without giving limits; the torque must exceed the 1 N·m disturbance "
               "steps and the thrust the +40 % plant's weight (10.2 N)",
               {{"15 N, 1.5 N·m", everywhere({"plant.actuator.thrust_max_n=15", "plant.actuator.torque_max_nm=[1.5,1.5,1.5]"})},
                {"30 N, 3 N·m", everywhere({"plant.actuator.thrust_max_n=30", "plant.actuator.torque_max_nm=[3,3,3]"})}}});
  s.push_back({"MPC sampling time", "controller.outer.dt_s", "0.1 s",
               "not given; the hover poles sit near −1 rad/s for Δt from 0.01 to 0.3 s (IMPLEMENTATION_NOTES §4)",
               {{"0.05 s", everywhere({"controller.outer.dt_s=0.05"})}, {"0.2 s", everywhere({"controller.outer.dt_s=0.2"})}}});
  {
    // The paper gives ξ0 and η0 but no rates: at rest (shipped) or already moving with the reference.
    const auto vel = [](const Scenario& sc) { return make_reference(sc.reference)->sample(0.0).position[1]; };
    s.push_back({"initial state", "initial_state.velocity_mps", "at rest",
                 "ξ0 and η0 are given, the initial rates are not: at rest, or moving with the reference at t = 0",
                 {{"moving with the reference",
                   {{"initial_state.velocity_mps=" + vec3(vel(circle))}, {}, {"initial_state.velocity_mps=" + vec3(vel(helix))}}}}});
  }
  s.push_back({"helix plant", "plant.mass_scale, plant.inertia_scale, plant.cross_inertia_kgm2 (helix)",
               "+40 %, with cross inertia",
               "section 6 announces ±40 % uncertainty for the simulations but does not say which plant the helix flies",
               {{"nominal model", {{}, {}, {"plant.mass_scale=1", "plant.inertia_scale=1",
                                             "plant.cross_inertia_kgm2={xy: 0, xz: 0, yz: 0}"}}},
                {"−40 %", {{}, {}, {"plant.mass_scale=0.6", "plant.inertia_scale=0.6"}}}}});
  s.push_back({"circle uncertainty sign", "plant.mass_scale, plant.inertia_scale (circle)", "+40 %",
               "\"40 % in the uncertainty\" without a sign", {{"−40 %", {{"plant.mass_scale=0.6", "plant.inertia_scale=0.6"}, {}, {}}}}});
  s.push_back({"cross inertia", "plant.cross_inertia_kgm2", "xy 1e-4, xz 8e-5, yz 6e-5 kg·m²",
               "the paper's \"more accurate model\" has cross terms of unstated size and sign",
               {{"none", everywhere({"plant.cross_inertia_kgm2={xy: 0, xz: 0, yz: 0}"})},
                {"sign flipped", everywhere({"plant.cross_inertia_kgm2={xy: -0.0001, xz: -0.00008, yz: -0.00006}"})},
                {"doubled", everywhere({"plant.cross_inertia_kgm2={xy: 0.0002, xz: 0.00016, yz: 0.00012}"})}}});
  s.push_back({"baseline R_z", "controller.outer.R_z (baseline)", "1e-4 (the tuning protocol's result)",
               "the paper tuned the baseline's altitude weights \"to present a similar performance\" without giving them; "
               "the protocol ends at the range's floor, and larger weights are as plausible a reading",
               {{"1e-3", {{}, {"controller.outer.R_z=0.001"}, {}}},
                {"1e-2", {{}, {"controller.outer.R_z=0.01"}, {}}},
                {"1e-1", {{}, {"controller.outer.R_z=0.1"}, {}}}}});
  return s;
}

std::vector<Hypothesis> phi_theta_hypotheses() {
  return {
      {"H1", "φ, θ ISE taken against the MPC's raw (unfiltered) angles, for both structures",
       {{"metrics.attitude_reference=unfiltered"}, {}, {}}},
      {"H2", "the baseline without the attitude prefilter (the MPC's staircase φ_d, θ_d, zero rate and acceleration)",
       {{}, {"controller.outer.prefilter=false"}, {}}},
      {"H3", "the baseline's φ_d, θ_d from MPCxyz's accelerations by the small-angle inversion",
       {{}, {"controller.outer.attitude_inversion=small_angle"}, {}}},
      {"H4", "the baseline's attitude loop at 100 Hz", {{}, {"controller.inner.rate_hz=100"}, {}}},
      {"H5", "the baseline's attitude loop at 20 Hz", {{}, {"controller.inner.rate_hz=20"}, {}}},
      {"H6", "the baseline's attitude law without integral action (ω3 = 0)", {{}, {"controller.inner.omega3=0"}, {}}},
      {"H7", "the baseline's prefilter slower, 5 rad/s", {{}, {"controller.outer.prefilter_bandwidth_radps=5"}, {}}},
      {"H8", "the attitude prefilter off for both structures (each scored against the MPC's staircase angles)",
       {{"controller.outer.prefilter=false"}, {}, {}}},
  };
}

Level independent_choices() {
  const std::vector<std::string> common{"controller.outer.prefilter_bandwidth_radps=20", "controller.outer.terminal=dare_plus_q",
                                        "plant.actuator.thrust_max_n=30", "plant.actuator.torque_max_nm=[3,3,3]"};
  return {"prefilter 20 rad/s, terminal dare_plus_q, 30 N / 3 N·m, helix on the nominal plant",
          {common, {}, joined(common, {"plant.mass_scale=1", "plant.inertia_scale=1",
                                       "plant.cross_inertia_kgm2={xy: 0, xz: 0, yz: 0}"})}};
}

json tally_verdicts(const std::vector<std::pair<std::string, const json*>>& configs, const std::string& experiment,
                    const std::function<bool(const json&)>& holds_in) {
  int holds = 0, counted = 0;
  std::vector<std::string> failing, diverged;
  json unsettled = json::array(), duplicates = json::array();
  std::map<std::string, std::string> first_with;  // identity → the first counted configuration that flies it
  for (const auto& [label, r] : configs) {
    const json& c = *r;
    if (!c[experiment + "_ok"].get<bool>()) {
      diverged.push_back(label);
      continue;
    }
    if (!c[experiment + "_settled"].get<bool>()) {
      unsettled.push_back({{"label", label}, {"outcome", c[experiment + "_outcome"]}});
      continue;
    }
    const std::string id = c.value(experiment + "_identity", std::string());
    if (!id.empty()) {
      const auto [it, fresh] = first_with.emplace(id, label);
      if (!fresh) {
        duplicates.push_back({{"label", label}, {"same_as", it->second}});
        continue;
      }
    }
    ++counted;
    const bool h = holds_in(c);
    holds += h;
    if (!h) failing.push_back(label);
  }
  return json{{"holds", holds}, {"of", counted}, {"failing", failing}, {"diverged", diverged},
              {"unsettled", unsettled}, {"duplicates", duplicates}};
}

json sensitivity_study(const SensitivityFiles& f, const ScenarioSource& load, const std::vector<std::string>& user,
                       int threads, const ScenarioIdentity& identity) {
  const std::vector<OpenSetting> settings = open_settings(load(f.proposed, user), load(f.helix, user));
  json out;
  out["files"] = {{"proposed", f.proposed}, {"baseline", f.baseline}, {"helix", f.helix}, {"helix_off", f.helix_off}};
  out["user_sets"] = user;
  out["ratio_band"] = kTable2RatioBand;
  out["paper_ratio"] = arr(paper_ratios());
  std::vector<std::string> paper_verdicts;
  for (double p : paper_ratios()) paper_verdicts.push_back(verdict(p));
  out["paper_verdict"] = paper_verdicts;
  out["claim_keys"] = kClaimKeys;
  out["near_miss_band"] = kNearMissBand;
  const json shipped = evaluate(f, load, identity, user, {}, threads, true);
  out["shipped"] = shipped;

  // Every configuration flown, for the ranges and the claim counts: shipped, each level, the factorial.
  std::vector<json> results;  // referred to by index in `flown`
  std::vector<std::pair<std::string, std::size_t>> flown{{"shipped", SIZE_MAX}};

  json factors = json::array();
  std::vector<double> effect(settings.size(), 0.0);
  std::vector<std::size_t> strongest(settings.size(), 0);
  for (std::size_t k = 0; k < settings.size(); ++k) {
    const OpenSetting& st = settings[k];
    json levels = json::array();
    std::array<double, 6> lo, hi;
    for (int i = 0; i < 6; ++i) lo[i] = hi[i] = shipped["ratio"][i].get<double>();
    for (std::size_t l = 0; l < st.levels.size(); ++l) {
      const Level& lv = st.levels[l];
      results.push_back(evaluate(f, load, identity, user, lv.sets, threads, true));
      const json& r = results.back();
      flown.emplace_back(st.name + ": " + lv.value, results.size() - 1);
      double e = 0.0;
      // Only a configuration whose circle runs settled draws a bar (a diverged or unsettled one counts nowhere).
      for (int i = 0; i < 6 && r["circle_settled"].get<bool>(); ++i) {
        const double v = r["ratio"][i].get<double>();
        lo[i] = std::min(lo[i], v);
        hi[i] = std::max(hi[i], v);
        e = std::max(e, log_distance(r["ratio"], shipped["ratio"], i));
      }
      if (e > effect[k]) {
        effect[k] = e;
        strongest[k] = l;
      }
      levels.push_back({{"value", lv.value}, {"sets", sets_json(lv.sets)}, {"result", r}});
    }
    factors.push_back({{"name", st.name}, {"keys", st.keys}, {"shipped", st.shipped}, {"why", st.why},
                       {"levels", levels}, {"low", arr(lo)}, {"high", arr(hi)}, {"effect", effect[k]}});
  }
  out["factors"] = factors;

  // The factorial over the three settings whose strongest level moves a ratio most (|ln r/r_shipped|).
  std::vector<std::size_t> order(settings.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return effect[a] > effect[b]; });
  order.resize(std::min<std::size_t>(3, order.size()));
  json fact = {{"factors", json::array()}, {"runs", json::array()}};
  for (std::size_t k : order)
    fact["factors"].push_back({{"name", settings[k].name}, {"level", settings[k].levels[strongest[k]].value},
                               {"effect", effect[k]}});
  for (unsigned mask = 1; mask < (1u << order.size()); ++mask) {
    Overrides o;
    std::vector<bool> on;
    std::string label;
    for (std::size_t b = 0; b < order.size(); ++b) {
      on.push_back(mask & (1u << b));
      if (!on.back()) continue;
      const OpenSetting& st = settings[order[b]];
      o = joined(o, st.levels[strongest[order[b]]].sets);
      label += (label.empty() ? "" : " + ") + st.name + ": " + st.levels[strongest[order[b]]].value;
    }
    results.push_back(evaluate(f, load, identity, user, o, threads, true));
    if (std::popcount(mask) > 1) flown.emplace_back(label, results.size() - 1);  // singles are flown above
    fact["runs"].push_back({{"on", on}, {"label", label}, {"result", results.back()}});
  }
  out["factorial"] = fact;

  // Ranges of the ratios and how often each verdict holds, over every configuration flown.
  auto result_of = [&](std::size_t idx) -> const json& { return idx == SIZE_MAX ? shipped : results[idx]; };
  std::vector<std::pair<std::string, const json*>> configs;
  for (const auto& [label, idx] : flown) configs.emplace_back(label, &result_of(idx));
  json ranges = json::array();
  for (int i = 0; i < 6; ++i) {
    double mn = 1e300, mx = -1e300;
    std::string at_min, at_max;
    for (const auto& [label, r] : configs) {
      if (!(*r)["circle_settled"].get<bool>()) continue;  // diverged or unsettled: listed, never counted
      const double v = (*r)["ratio"][i].get<double>();
      if (v < mn) { mn = v; at_min = label; }
      if (v > mx) { mx = v; at_max = label; }
    }
    const json agree = tally_verdicts(configs, "circle", [i](const json& r) { return r["table2_agrees"][i].get<bool>(); });
    ranges.push_back({{"min", mn}, {"max", mx}, {"at_min", at_min}, {"at_max", at_max}, {"agree", agree["holds"]},
                      {"of", agree["of"]}});
  }
  out["ranges"] = ranges;
  // Which configurations each experiment counts: diverged, unsettled and duplicates listed apart.
  for (const char* e : {"circle", "helix"}) {
    const json all = tally_verdicts(configs, e, [](const json&) { return true; });
    out[std::string(e) + "_counted"] = {{"of", all["of"]}, {"diverged", all["diverged"]},
                                        {"unsettled", all["unsettled"]}, {"duplicates", all["duplicates"]}};
  }
  json claims = json::array();
  for (std::size_t c = 0; c < kClaimKeys.size(); ++c) {
    json t = tally_verdicts(configs, "helix", [c](const json& r) { return r["claims"][c].get<bool>(); });
    t["key"] = kClaimKeys[c];
    claims.push_back(t);
  }
  out["nominal_similar"] = tally_verdicts(configs, "circle", [](const json& r) { return r["nominal_similar"].get<bool>(); });
  out["claims"] = claims;
  out["configurations"] = flown.size();

  // Where the prefilter's lag costs the xy loop its margin: the proposed controller's +40 % circle.
  {
    std::vector<Scenario> probe;
    const std::vector<double> w{4, 5, 5.8, 6, 6.5, 7, 8, 10, 20};
    for (double v : w)
      probe.push_back(load(f.proposed, joined(user, {"controller.outer.prefilter_bandwidth_radps=" + std::to_string(v)})));
    const std::vector<RunOutput> r = run_scenarios(probe, threads, Record::none);
    json rows = json::array();
    for (std::size_t k = 0; k < w.size(); ++k)
      rows.push_back({{"bandwidth_radps", w[k]}, {"status", outcome(r[k])}, {"settled", tracks(r[k])},
                      {"ended_ok", r[k].sim.status.code == ExitCode::ok},
                      {"observed", r[k].settling.observed}, {"ise_x", r[k].metrics.ise[0]},
                      {"ise_y", r[k].metrics.ise[1]}, {"t_end_s", r[k].sim.duration_s()},
                      {"final_max_error_m", r[k].settling.max_position_error_m},
                      {"trend", r[k].settling.trend_observed ? json(r[k].settling.trend) : json(nullptr)},
                      {"trend_span_s", r[k].settling.trend_span_s},
                      {"final_window_s", {r[k].settling.window_start_s, r[k].settling.window_end_s}},
                      {"tilt_clamped_fraction", r[k].sim.steps > 0 ? static_cast<double>(r[k].sim.tilt_clamped_steps) /
                                                                         static_cast<double>(r[k].sim.steps)
                                                                   : 0.0}});
    out["prefilter_probe"] = rows;
  }

  // The independent re-implementation's choices, by overrides alone.
  const Level ind = independent_choices();
  out["independent"] = {{"value", ind.value}, {"sets", sets_json(ind.sets)},
                        {"result", evaluate(f, load, identity, user, ind.sets, threads, true)}};

  // Hypotheses for φ, θ: alone and in pairs, scored against the paper's six ratios.
  const std::vector<Hypothesis> hs = phi_theta_hypotheses();
  const json paper = arr(paper_ratios());
  json hyp = json::array();
  auto score = [&](const std::string& id, const std::string& text, const Overrides& o) {
    json r = evaluate(f, load, identity, user, o, threads, false);
    double all = 0.0, pt = 0.0;
    for (int i = 0; i < 6; ++i) {
      const double d = log_distance(r["ratio"], paper, i);
      all = std::max(all, d);
      if (i == 3 || i == 4) pt = std::max(pt, d);
    }
    const bool ok = r["circle_settled"].get<bool>();  // a run that did not settle explains nothing: no distance
    hyp.push_back({{"id", id}, {"text", text}, {"sets", sets_json(o)}, {"result", r},
                   {"distance_all", ok ? json(all) : json(nullptr)}, {"distance_phi_theta", ok ? json(pt) : json(nullptr)}});
  };
  score("H0", "as built (no switch)", {});
  for (const Hypothesis& h : hs) score(h.id, h.text, h.sets);
  for (std::size_t a = 0; a < hs.size(); ++a)
    for (std::size_t b = a + 1; b < hs.size(); ++b)
      if (!(hs[a].id == "H4" && hs[b].id == "H5"))  // two rates for the same loop
        score(hs[a].id + "+" + hs[b].id, hs[a].text + "; and " + hs[b].text, joined(hs[a].sets, hs[b].sets));
  // A pair that flies exactly what one of its switches flies alone (H2+H7: with the prefilter off, its
  // bandwidth does nothing) is marked, so the pages do not rank it as a combination.
  for (json& h : hyp) {
    const std::string id = h["id"];
    if (id.find('+') == std::string::npos || !h["result"]["ok"].get<bool>()) continue;
    for (const json& single : hyp) {
      const std::string sid = single["id"];
      if (sid.find('+') != std::string::npos || sid == "H0" || !single["result"]["ok"].get<bool>()) continue;
      if (id.rfind(sid + "+", 0) != 0 && id.substr(id.find('+') + 1) != sid) continue;  // one of its two switches
      if (single["result"]["ratio"] == h["result"]["ratio"] && single["result"]["proposed_ise"] == h["result"]["proposed_ise"]) {
        h["same_as"] = sid;
        break;
      }
    }
  }
  out["hypotheses"] = hyp;
  out["fit_threshold"] = std::log(1.25);  // "reproduces" a ratio: within 25 % of the paper's
  return out;
}

}  // namespace quadtrack

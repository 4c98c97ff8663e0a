// runs.csv and summary.json of a campaign, and the runs.csv parser `merge` uses.
#include "io/campaign_files.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace quadtrack {

namespace {

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c == '\n' || c == '\r' ? ' ' : c;
  }
  return q + "\"";
}

/// Splits one CSV line (RFC 4180 quotes, no embedded newlines).
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> f(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') f.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else f.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      f.emplace_back();
    } else {
      f.back() += c;
    }
  }
  return f;
}

/// A whole finite number, or throws.
double strict_double(const std::string& s) {
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v))
    throw std::invalid_argument("'" + s + "' is not a finite number");
  return v;
}

}  // namespace

std::string runs_csv(const UncertaintySet& u, const std::vector<SweepRow>& rows) {
  std::ostringstream os;
  os << "index";
  for (const std::string& n : u.names) os << "," << n;
  os << ",status,settled,settle_max_error_m";
  for (const char* m : {"ise", "iae", "rmse"})
    for (const char* n : kStateNames) os << "," << m << "_" << n;
  os << ",status_reason\n";
  char buf[40];
  auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.17g", v);
    os << buf;
  };
  for (const SweepRow& r : rows) {
    os << r.index;
    for (double f : r.factors) put(f);
    os << "," << to_string(r.status);
    if (r.status == ExitCode::invalid_config) {
      os << std::string(20, ',');  // not flown: no verdict, no metrics
    } else {
      if (r.status == ExitCode::ok && !r.settle_observed) {
        os << ",,";  // ok, but no window was left after the last disturbance: not observed
      } else {
        os << "," << (r.settled ? 1 : 0);
        put(r.settle_max_error_m);
      }
      for (double v : r.ise) put(v);
      for (double v : r.iae) put(v);
      for (double v : r.rmse) put(v);
    }
    os << "," << csv_quote(r.reason) << "\n";
  }
  return os.str();
}

std::vector<SweepRow> parse_runs_csv(const std::string& text, std::vector<std::string>& names, const std::string& label) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) throw std::invalid_argument(label + ": empty runs.csv");
  const std::vector<std::string> header = csv_fields(line);
  const auto st = std::find(header.begin(), header.end(), "status");
  if (header.empty() || header[0] != "index" || st == header.end() || header.end() - st != 22 ||
      header.back() != "status_reason")
    throw std::invalid_argument(label + ": not a quadtrack runs.csv (header '" + line.substr(0, 200) + "')");
  // Every column after the sampled factors is the writer's, by name and in order.
  {
    std::vector<std::string> want{"status", "settled", "settle_max_error_m"};
    for (const char* m : {"ise", "iae", "rmse"})
      for (const char* n : kStateNames) want.push_back(std::string(m) + "_" + n);
    want.push_back("status_reason");
    for (std::size_t i = 0; i < want.size(); ++i)
      if (st[static_cast<std::ptrdiff_t>(i)] != want[i])
        throw std::invalid_argument(label + ": not a quadtrack runs.csv: column '" + st[static_cast<std::ptrdiff_t>(i)] +
                                    "' where the writer puts '" + want[i] + "'");
  }
  names.assign(header.begin() + 1, st);
  std::vector<SweepRow> rows;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    const std::string where = label + ":" + std::to_string(lineno) + ": ";
    const std::vector<std::string> f = csv_fields(line);
    if (f.size() != header.size())
      throw std::invalid_argument(where + "expected " + std::to_string(header.size()) + " fields, found " +
                                  std::to_string(f.size()));
    SweepRow r;
    std::size_t k = 0;
    std::string sample;  // "sample N: " once the index is read
    try {
      const double index = strict_double(f[k]);
      if (index < 0 || index != std::floor(index) || index > 2147483647.0)
        throw std::invalid_argument("'" + f[k] + "' is not a sample index (a whole number >= 0)");
      r.index = static_cast<int>(index);
      sample = "sample " + f[k] + ": ";
      ++k;
      for (std::size_t p = 0; p < names.size(); ++p, ++k) r.factors.push_back(strict_double(f[k]));
      const std::string& status = f[k++];
      const std::optional<ExitCode> code = exit_code_from_string(status);
      if (!code) throw std::invalid_argument("status '" + status + "' is not one of " + exit_code_words());
      r.status = *code;
      // Empty: not flown (invalid_config: always) or, for an ok run, settling not observed; then both are.
      // A failed run (diverged, controller_failed) always has its verdict, 0.
      const bool may_be_empty = r.status == ExitCode::ok || r.status == ExitCode::invalid_config;
      if (r.status == ExitCode::invalid_config && !f[k].empty())
        throw std::invalid_argument("'" + f[k] + "' for a sample that was not flown (expected empty)");
      r.settle_observed = !(may_be_empty && f[k].empty());
      if (r.settle_observed) {
        if (f[k] != "0" && f[k] != "1") throw std::invalid_argument("'" + f[k] + "' is not 0 or 1");
        r.settled = f[k] == "1";
        if (r.settled && r.status != ExitCode::ok)
          throw std::invalid_argument("1 for a run that did not end ok (only an ok run can settle)");
      }
      ++k;
      if (r.settle_observed) {
        r.settle_max_error_m = strict_double(f[k]);
        if (r.settle_max_error_m < 0) throw std::invalid_argument("'" + f[k] + "' is not an error size (>= 0)");
      }
      else if (!f[k].empty()) throw std::invalid_argument("'" + f[k] + "' beside an empty `settled` (expected empty)");
      ++k;
      for (auto* arr : {&r.ise, &r.iae, &r.rmse})
        for (int i = 0; i < 6; ++i, ++k) {
          if (r.status == ExitCode::invalid_config) {
            if (!f[k].empty()) throw std::invalid_argument("'" + f[k] + "' for a sample that was not flown (expected empty)");
            continue;
          }
          (*arr)[i] = strict_double(f[k]);
        }
      r.reason = f[k];
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + sample + header[std::min(k, header.size() - 1)] + ": " + e.what());
    }
    rows.push_back(r);
  }
  return rows;
}

ScoredWindow scored_window(double dt_s, double duration_s, double window_start_s, double window_end_s) {
  // The same products as the simulator's t = k·dt and the accumulator's 1e-12 s slack at each end.
  const long steps = std::lround(duration_s / dt_s);
  const double t1 = window_end_s > 0 ? window_end_s : 1e300;
  long first = std::max(0L, static_cast<long>(std::ceil((window_start_s - 1e-12) / dt_s)) - 1);
  while (first <= steps && first * dt_s < window_start_s - 1e-12) ++first;
  long last = std::min(steps, static_cast<long>(std::min(t1 / dt_s, static_cast<double>(steps))) + 1);
  while (last >= 0 && last * dt_s > t1 + 1e-12) --last;
  ScoredWindow w;
  w.full_s = first <= last ? last * dt_s - first * dt_s : 0.0;
  return w;
}

std::string impossible_row(const SweepRow& r, const ScoredWindow& w) {
  if (r.status == ExitCode::invalid_config) return "";  // not flown: its metrics are empty (the parser's check)
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  const std::array<std::pair<const char*, const std::array<double, 6>*>, 3> cols{
      {{"ise", &r.ise}, {"iae", &r.iae}, {"rmse", &r.rmse}}};
  for (const auto& [m, a] : cols)
    for (int i = 0; i < 6; ++i)
      if ((*a)[i] < 0)
        return std::string(m) + "_" + kStateNames[i] + " is " + num((*a)[i]) + ": an integral of a square or an absolute value, or a root mean square, is never negative";
  if (r.status == ExitCode::ok && !r.reason.empty())
    return "status_reason is '" + r.reason.substr(0, 80) + "' for a run that ended ok (the sweep writes none)";
  if (r.status != ExitCode::ok && r.reason.empty()) return "status_reason is empty for a run that ended " + to_string(r.status);
  // runs.csv holds 17 significant digits (a round trip), and sqrt(ISE/T) and T = ISE/RMSE/RMSE each add a
  // few ulp (1e-16): 1e-12 is far above that and far below any edit that changes a result.
  constexpr double rel = 1e-12;
  int ref = -1;  // the column whose T the others must share
  double T = -1.0;
  for (int i = 0; i < 6; ++i) {
    const double ise = r.ise[i], rmse = r.rmse[i];
    const std::string c = kStateNames[i];
    if ((ise == 0) != (rmse == 0))
      return "rmse_" + c + " is " + num(rmse) + " beside ise_" + c + " " + num(ise) + ": RMSE = sqrt(ISE / T) is zero exactly when ISE is";
    if (ise < 1e-290) continue;  // zero, or too small for a ratio of full precision
    const double Ti = ise / rmse / rmse;
    if (ref < 0) {
      ref = i, T = Ti;
    } else if (std::abs(Ti - T) > rel * T) {
      return "rmse_" + c + " " + num(rmse) + " and ise_" + c + " " + num(ise) + " give a scored window of " + num(Ti) + " s, rmse_" +
             kStateNames[ref] + " and ise_" + kStateNames[ref] + " one of " + num(T) + " s: RMSE = sqrt(ISE / T), one T for every column";
    }
  }
  if (ref >= 0) {
    const std::string c = kStateNames[ref];
    if (r.status == ExitCode::ok && std::abs(T - w.full_s) > rel * w.full_s)
      return "rmse_" + c + " " + num(r.rmse[ref]) + " with ise_" + c + " " + num(r.ise[ref]) + " gives a scored window of " + num(T) +
             " s, but a run that ended ok was scored over sweep.yaml's " + num(w.full_s) + " s: RMSE = sqrt(ISE / T)";
    if (r.status != ExitCode::ok && T > w.full_s * (1 + rel))
      return "rmse_" + c + " " + num(r.rmse[ref]) + " with ise_" + c + " " + num(r.ise[ref]) + " gives a scored window of " + num(T) +
             " s, longer than sweep.yaml's " + num(w.full_s) + " s: RMSE = sqrt(ISE / T)";
  }
  const double Tb = ref >= 0 ? T : w.full_s;
  for (int i = 0; i < 6; ++i)
    // A column whose squares underflowed (errors below 1e-154 throughout) has ISE 0 beside a tiny IAE.
    if (r.iae[i] > Tb * r.rmse[i] * (1 + rel) + Tb * 1e-150)
      return std::string("iae_") + kStateNames[i] + " is " + num(r.iae[i]) + ", more than T·RMSE = " + num(Tb * r.rmse[i]) +
             " (T = " + num(Tb) + " s): IAE² <= T·ISE for any error";
  return "";
}

std::string summary_json(const SweepSummary& s, const std::vector<SweepRow>&, bool interrupted) {
  nlohmann::json j;
  j["runs"] = s.runs;
  j["invalid_configs"] = s.invalid_configs;
  j["failures"] = s.failures;
  j["failure_rate_ci95"] = {s.failure_rate_ci_low, s.failure_rate_ci_high};
  j["interrupted"] = interrupted;
  j["ok_runs"] = s.ok_runs;
  j["settled_runs"] = s.settled_runs;  // ok runs whose final window settled (metrics.json's `settled`)
  j["settling_not_observed_runs"] = s.settling_not_observed_runs;  // ok runs whose final window was empty
  // Statistics over the runs that ended ok; with none there are none (not zeros), and the key is absent.
  for (int i = 0; s.ok_runs > 0 && i < 6; ++i) {
    const StateSummary& x = s.ise[i];
    j["ise"][kStateNames[i]] = {{"mean", x.mean}, {"median", x.median}, {"p95", x.p95}, {"worst", x.worst}, {"cvar95", x.cvar95}};
  }
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace quadtrack

#include "report.hpp"

#include "core/load.hpp"
#include "core/outputs.hpp"
#include "sweep/csv.hpp"
#include "sweep/files.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace jumpsim::optim {

using nlohmann::json;

json sample_json(const Sample& s) {
  json j = {{"value", s.x}, {"output", number_or_null(s.f)}, {"status", s.ok() ? "ok" : s.status}};
  if (!s.ok() && s.status == "ok") j["status"] = "nan_output";
  if (!s.message.empty()) j["message"] = s.message;
  if (*s.epj_end) j["epj_end"] = s.epj_end;
  return j;
}

json root_json(const Root& r) {
  json j = {{"value", r.value},
            {"kind", root_kind_name(r.kind)},
            {"bracket", {r.bracket_lo, r.bracket_hi}},
            {"output", number_or_null(r.output)},
            {"simulations", r.simulations},
            {"refined_bracket", {number_or_null(r.refined_lo), number_or_null(r.refined_hi)}},
            {"output_at_refined_bracket", {number_or_null(r.output_lo), number_or_null(r.output_hi)}}};
  if (r.failed_simulations) j["failed_simulations"] = r.failed_simulations;
  if (r.failed_scan_points) j["failed_scan_points"] = r.failed_scan_points;
  if (!r.nlopt_result.empty()) j["nlopt_result"] = r.nlopt_result;
  if (!r.message.empty()) j["message"] = r.message;
  return j;
}

json roots_json(const RootReport& r) {
  json roots = json::array(), scan = json::array();
  for (const Root& root : r.roots) roots.push_back(root_json(root));
  for (const Sample& s : r.scan) scan.push_back(sample_json(s));
  json j = {{"roots", roots}, {"simulations", r.simulations}, {"failed_scan_points", r.failed_scan_points}, {"scan", scan}};
  if (!r.message.empty()) j["message"] = r.message;
  return j;
}

json parameters_json(const SearchSpec& s, const std::vector<double>& x) {
  json j = json::object();
  for (std::size_t i = 0; i < x.size() && i < s.parameters.size(); ++i) j[s.parameters[i].name] = x[i];
  return j;
}

json starts_json(const SearchSpec& s, const MinimizeReport& r, double sense) {
  json out = json::array();
  for (const StartReport& st : r.starts)
    out.push_back({{"start", st.start},
                   {"from", parameters_json(s, st.x0)},
                   {"best", parameters_json(s, st.x)},
                   {"objective", number_or_null(sense * st.objective)},
                   {"feasible", st.feasible},
                   {"max_violation", number_or_null(st.max_violation)},
                   {"evaluations", st.evaluations},
                   {"failures", st.failures},
                   {"restarts", st.restarts},
                   {"nlopt_code", result_code_name(st.code)},
                   {"nlopt_result", st.result}});
  return out;
}

std::string csv_line(const std::vector<std::string>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) out += ',';
    sweep::append_csv_field(out, fields[i]);
  }
  return out + "\n";
}

void write_file(const std::string& path, const std::string& text) { sweep::write_whole_file(path, text); }

std::string history_csv(const SearchSpec& s, const std::vector<HistoryColumn>& output_columns, const std::vector<Record>& history,
                        const std::string& objective_column) {
  const bool roles = std::any_of(history.begin(), history.end(), [](const Record& rec) { return *rec.role != 0; });
  std::vector<std::string> header{"start", "evaluation"};
  if (roles) header.push_back("role");
  for (const Parameter& p : s.parameters) header.push_back(p.name);
  for (const HistoryColumn& c : output_columns) header.push_back(c.name);
  header.insert(header.end(), {objective_column, "status", "message"});
  std::string out = csv_line(header);
  std::vector<std::string> row;
  for (const Record& rec : history) {
    row = {std::to_string(rec.start), std::to_string(rec.index)};
    if (roles) row.push_back(rec.role);
    for (double x : rec.x) row.push_back(format_number(x));
    for (std::size_t i = 0; i < output_columns.size(); ++i) {
      const double v = i < rec.evaluation.outputs.size() ? rec.evaluation.outputs[i] : NAN;
      row.push_back(output_columns[i].field ? sweep::output_text(*output_columns[i].field, v) : format_number(v));
    }
    row.push_back(format_number(rec.objective_seen));
    row.push_back(rec.evaluation.status);
    row.push_back(rec.evaluation.message);
    out += csv_line(row);
  }
  return out;
}

namespace {

// A number for a person: 6 significant digits ("nan" for null).
std::string shown(const json& v) {
  if (!v.is_number()) return v.is_boolean() ? (v.get<bool>() ? "true" : "false") : v.is_string() ? v.get<std::string>() : "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
  return buf;
}

std::string assignments(const json& parameters) {
  std::string out;
  for (const auto& [name, value] : parameters.items()) out += (out.empty() ? "" : ", ") + name + " = " + shown(value);
  return out;
}

void root_lines(const json& r, const std::string& prefix, std::vector<std::string>& out) {
  const std::string name = r.value("name", std::string("x")), output = r.value("output", std::string("output"));
  const json& roots = r.at("roots");
  if (roots.empty()) {
    out.push_back(prefix + "no root of " + output + " in " + name + " = " + shown(r.at("bounds")[0]) + " .. " + shown(r.at("bounds")[1]) +
                  (r.contains("message") ? "; " + r["message"].get<std::string>() : ""));
    return;
  }
  for (std::size_t k = 0; k < roots.size(); ++k) {
    const json& root = roots[k];
    out.push_back(prefix + "root " + std::to_string(k) + ": " + name + " = " + shown(root.at("value")) + " (" +
                  root.at("kind").get<std::string>() + "), " + output + " = " + shown(root.at("output")));
  }
}

}  // namespace

std::vector<std::string> answer_lines(const json& result, std::size_t worst_residuals) {
  std::vector<std::string> out;
  const std::string mode = result.value("mode", std::string());
  if (mode == "zero_crossing") {
    if (!result.contains("curve")) {
      root_lines(result, "", out);
      return out;
    }
    const std::string trace = result.at("trace").at("name").get<std::string>();
    for (const json& entry : result.at("curve")) {
      json r = entry;
      r["name"] = result.at("name");
      r["output"] = result.at("output");
      r["bounds"] = result.at("bounds");
      root_lines(r, trace + " = " + shown(entry.at(trace)) + ": ", out);
    }
    return out;
  }
  if (mode == "minimize" || mode == "maximize") {
    const json& best = result.at("best");
    if (best.is_null()) {
      out.push_back("no best point: " + result.value("message", std::string("every evaluation failed")));
      return out;
    }
    const std::string objective = result.at("objective").get<std::string>();
    out.push_back(std::string("best") + (best.value("feasible", false) ? "" : " (infeasible)") + ": " + objective + " = " +
                  shown(best.at(objective)) + " at " + assignments(best.at("parameters")));
    for (const json& c : best.at("constraints"))
      out.push_back("  " + c.at("constraint").get<std::string>() + ": " + shown(c.at("value")) +
                    (c.at("satisfied").get<bool>() ? " (met)" : " (violated)"));
    return out;
  }
  if (mode == "calibrate") {
    const json& fitted = result.at("fitted");
    if (fitted.is_null()) {
      out.push_back("nothing fitted: " + result.value("message", std::string("every evaluation failed")));
      return out;
    }
    out.push_back("fitted: objective " + shown(result.at("objective")) + " (sum of weighted squares)");
    for (const auto& [name, value] : fitted.items()) out.push_back("  " + name + " = " + shown(value));
    std::vector<const json*> rows;
    for (const json& r : result.at("residuals")) rows.push_back(&r);
    auto square = [](const json* r) {
      const json& w = r->at("weighted_square");
      return w.is_number() ? w.get<double>() : HUGE_VAL;
    };
    std::stable_sort(rows.begin(), rows.end(), [&](const json* a, const json* b) { return square(a) > square(b); });
    if (rows.size() > worst_residuals) rows.resize(worst_residuals);
    out.push_back("worst residuals:");
    for (const json* r : rows)
      out.push_back("  " + r->at("case").get<std::string>() + " " + r->at("output").get<std::string>() + " = " + shown(r->at("value")) +
                    ", target " + r->at("side").get<std::string>() + " " + shown(r->at("target")) + ", residual " +
                    shown(r->at("residual")) + ", weighted square " + shown(r->at("weighted_square")) + ", " +
                    r->at("status").get<std::string>());
  }
  return out;
}

}  // namespace jumpsim::optim

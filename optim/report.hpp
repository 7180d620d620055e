// What an optimisation reports: JSON for roots, scans and starts, and the CSV and model
// files beside the result (numbers as core's format_number, CSV fields as the sweep's).
#pragma once

#include "minimize.hpp"
#include "roots.hpp"
#include "study.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace jumpsim::optim {

nlohmann::json sample_json(const Sample& s);
nlohmann::json root_json(const Root& r);
// "roots", "scan", "simulations", "failed_scan_points", "message".
nlohmann::json roots_json(const RootReport& r);

nlohmann::json parameters_json(const SearchSpec& s, const std::vector<double>& x);  // {name: value}
// sense: +1, or -1 for a maximisation (NLopt minimised -objective; the user sees the objective).
nlohmann::json starts_json(const SearchSpec& s, const MinimizeReport& r, double sense = 1);

// The CSV lines of a table; fields quoted as the sweep quotes them.
std::string csv_line(const std::vector<std::string>& fields);

// Writes a whole file (sweep::write_whole_file: locked, atomically where the file is regular);
// an InputError with the reason if it cannot.
void write_file(const std::string& path, const std::string& text);

// A column of a history beside the parameters: a Record's output, written as the sweep CSV
// writes `field` (true/false, a category's name), or as a number when there is no field.
struct HistoryColumn {
  std::string name;
  const sweep::OutputField* field = nullptr;
};

// The history of a search: start, evaluation, the role of each evaluation (least squares only:
// start, trial or jacobian), every parameter, the outputs, the objective the optimiser was
// given (objective_column: "nlopt_objective", or "objective" for least squares), status,
// message.
std::string history_csv(const SearchSpec& s, const std::vector<HistoryColumn>& output_columns, const std::vector<Record>& history,
                        const std::string& objective_column = "nlopt_objective");

// The answer of a result JSON (run_optimize_study's), in lines for a person, numbers in the
// JSON's units: each root with its kind; or the best point, its objective and each
// constraint's value; or the fitted parameters and the residual table's worst rows.
std::vector<std::string> answer_lines(const nlohmann::json& result, std::size_t worst_residuals = 5);

}  // namespace jumpsim::optim

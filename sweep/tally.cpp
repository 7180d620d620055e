#include "tally.hpp"

#include "outputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace jumpsim::sweep {

NoFlip no_flip_of(double value) {
  if (std::isnan(value)) return NoFlip::unknown;
  return value != 0 ? NoFlip::yes : NoFlip::no;
}

NoFlip no_flip_of_text(std::string_view cell) {
  if (cell == "true") return NoFlip::yes;
  if (cell == "false") return NoFlip::no;
  return NoFlip::unknown;
}

namespace {

void count_in(std::vector<std::pair<std::string, std::uint64_t>>& counts, std::string_view key) {
  auto it = std::find_if(counts.begin(), counts.end(), [&](const auto& c) { return c.first == key; });
  if (it == counts.end()) counts.emplace_back(std::string(key), 1);
  else ++it->second;
}

}  // namespace

void Tally::add(std::string_view status, NoFlip no_flip, std::string_view epj_end) {
  if (!epj_end.empty()) {
    has_epj_end_ = true;
    count_in(epj_end_, epj_end == "nan" ? "unknown" : epj_end);
  }
  ++rows_;
  count_in(counts_, status);
  if (no_flip != NoFlip::absent) {
    has_no_flip_ = true;
    ++flip_[static_cast<int>(no_flip) + 1];
  }
}

std::uint64_t Tally::count(std::string_view status) const {
  for (const auto& c : counts_)
    if (c.first == status) return c.second;
  return 0;
}

nlohmann::json Tally::statuses_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, n] : counts_) j[name] = n;
  return j;
}

nlohmann::json Tally::no_flip_json() const {
  if (!has_no_flip_) return nullptr;
  const std::uint64_t all = flip_[0] + flip_[1] + flip_[2];
  return {{"true", flip_[2]}, {"false", flip_[1]}, {"unknown", flip_[0]},
          {"fraction_true", all ? static_cast<double>(flip_[2]) / static_cast<double>(all) : 0.0}};
}

std::string Tally::statuses_text() const {
  auto rank = [](const std::string& s) {
    const auto& order = status_order();
    return static_cast<std::size_t>(std::find(order.begin(), order.end(), s) - order.begin());
  };
  auto sorted = counts_;
  std::sort(sorted.begin(), sorted.end(), [&](const auto& x, const auto& y) {
    return rank(x.first) != rank(y.first) ? rank(x.first) < rank(y.first) : x.first < y.first;
  });
  std::string out;
  for (const auto& [name, n] : sorted) out += (out.empty() ? "" : ", ") + name + " " + std::to_string(n);
  return out.empty() ? "no rows" : out;
}

std::string Tally::no_flip_text() const {
  if (!has_no_flip_) return "";
  const std::uint64_t all = flip_[0] + flip_[1] + flip_[2];
  char pct[32];
  std::snprintf(pct, sizeof pct, "%.1f%%", all ? 100.0 * static_cast<double>(flip_[2]) / static_cast<double>(all) : 0.0);
  return std::to_string(flip_[2]) + " of " + std::to_string(all) + " points (" + pct + ") landed without flipping, " +
         std::to_string(flip_[1]) + " flipped, " + std::to_string(flip_[0]) + " did not land";
}

nlohmann::json Tally::epj_end_json() const {
  if (!has_epj_end_) return nullptr;
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, n] : epj_end_) j[name] = n;
  return j;
}

std::string Tally::epj_end_text() const {
  if (!has_epj_end_) return "";
  auto sorted = epj_end_;
  std::sort(sorted.begin(), sorted.end());  // the same text whatever order the rows came in
  std::string out;
  for (const auto& [name, n] : sorted) out += (out.empty() ? "" : ", ") + name + " " + std::to_string(n);
  return out;
}

}  // namespace jumpsim::sweep

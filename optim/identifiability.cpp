#include "identifiability.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

namespace jumpsim::optim {

Identifiability identifiability(const Eigen::MatrixXd& jacobian_u, double rank_tol) {
  Identifiability out;
  const Eigen::Index n = jacobian_u.cols();
  if (jacobian_u.size() == 0) return out;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(jacobian_u, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  const Eigen::MatrixXd& V = svd.matrixV();
  const double largest = s.size() ? s(0) : 0;
  for (Eigen::Index j = 0; j < s.size(); ++j) {
    out.singular_values.push_back(s(j));
    if (largest > 0 && s(j) > rank_tol * largest) ++out.rank;
    std::vector<Component> c;
    for (Eigen::Index i = 0; i < n; ++i)
      if (std::abs(V(i, j)) >= 0.1) c.push_back({static_cast<std::size_t>(i), V(i, j)});
    std::sort(c.begin(), c.end(), [](const Component& a, const Component& b) { return std::abs(a.weight) > std::abs(b.weight); });
    out.combinations.push_back(std::move(c));
  }
  for (Eigen::Index i = 0; i < n; ++i) out.determined.push_back(std::sqrt(V.row(i).head(out.rank).squaredNorm()));
  return out;
}

const char* determined_verdict(double determined) {
  if (determined >= 0.9) return "determined";
  if (determined < 0.1) return "not determined";
  return "partly";
}

}  // namespace jumpsim::optim

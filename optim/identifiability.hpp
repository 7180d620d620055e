// Which parameters a calibration's targets determine: the singular value decomposition of
// the final Jacobian of the weighted residuals in the bound-normalised parameters u (a unit
// of u is a parameter's whole bound width), so that the singular values compare parameters of
// any unit. A direction of parameter space whose singular value is at most rank_tol x the
// largest (and every direction beyond the residual count) changes no residual to first
// order: the fit carries those combinations along from its start.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace jumpsim::optim {

struct Component {
  std::size_t parameter;
  double weight;  // the singular vector's component (the vector has unit length)
};

struct Identifiability {
  std::vector<double> singular_values;             // descending, min(m, n) of them
  int rank = 0;                                    // those above rank_tol x the largest
  // Per parameter: the length of its unit vector's projection onto the determined directions,
  // from 0 (no target sees it) to 1 (the targets pin it down, alone or with others).
  std::vector<double> determined;
  std::vector<std::vector<Component>> combinations;  // per singular value: components of |weight| >= 0.1, largest first
};

Identifiability identifiability(const Eigen::MatrixXd& jacobian_u, double rank_tol);

// "determined" (>= 0.9), "partly" or "not determined" (< 0.1).
const char* determined_verdict(double determined);

}  // namespace jumpsim::optim

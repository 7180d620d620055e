// core/vector_ops replaces CVODE's serial vector operations and promises bit-identical
// results but for the weighted norms' summation order: every operation is run here on the
// same data through SUNDIALS' own serial vector and through ours, and the results are
// compared bit for bit.
#include "core/vector_ops.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace jumpsim {
namespace {

constexpr long kLength = 25;  // the prototype's state: 2 x 12 coordinates + dissipated energy

struct Vectors {
  SUNContext ctx = nullptr;
  std::vector<N_Vector> theirs, ours;  // same data, SUNDIALS' ops / ours

  explicit Vectors(int count) {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw std::runtime_error("SUNContext_Create failed");
    N_Vector proto_theirs = N_VNew_Serial(kLength, ctx), proto_ours = N_VNew_Serial(kLength, ctx);
    use_fast_vector_ops(proto_ours);
    std::mt19937_64 rng(20261212);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (int k = 0; k < count; ++k) {
      N_Vector a = N_VClone(proto_theirs), b = N_VClone(proto_ours);  // clones keep the ops
      for (long i = 0; i < kLength; ++i) NV_Ith_S(a, i) = NV_Ith_S(b, i) = u(rng) * (i % 7 == 0 ? 1e-9 : 1.0);
      theirs.push_back(a);
      ours.push_back(b);
    }
    N_VDestroy(proto_theirs);
    N_VDestroy(proto_ours);
  }
  ~Vectors() {
    for (N_Vector v : theirs) N_VDestroy(v);
    for (N_Vector v : ours) N_VDestroy(v);
    SUNContext_Free(&ctx);
  }
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same(N_Vector a, N_Vector b, const char* what) {
  for (long i = 0; i < kLength; ++i)
    EXPECT_TRUE(same_bits(NV_Ith_S(a, i), NV_Ith_S(b, i))) << what << " entry " << i << ": " << NV_Ith_S(a, i) << " vs " << NV_Ith_S(b, i);
}

TEST(VectorOps, ClonesCarryOurOperations) {
  Vectors v(1);
  EXPECT_NE(v.theirs[0]->ops->nvlinearsum, v.ours[0]->ops->nvlinearsum);
}

TEST(VectorOps, ElementwiseOperationsAreBitIdentical) {
  // Coefficient pairs that take each of SUNDIALS' special cases of z = a x + b y.
  const std::vector<std::pair<double, double>> coefficients{{1, 1}, {1, -1}, {-1, 1}, {2.5, 2.5}, {0.3, -0.3}, {1, 0.7},
                                                            {0.7, 1}, {-1, 0.4}, {0.4, -1}, {0.37, -2.1}};
  Vectors v(3);
  auto& T = v.theirs;
  auto& O = v.ours;
  for (const auto& [a, b] : coefficients) {
    N_VLinearSum(a, T[0], b, T[1], T[2]);
    N_VLinearSum(a, O[0], b, O[1], O[2]);
    expect_same(T[2], O[2], "linear sum");
    N_VLinearSum(a, T[0], b, T[2], T[2]);  // z aliasing y
    N_VLinearSum(a, O[0], b, O[2], O[2]);
    expect_same(T[2], O[2], "linear sum into y");
    N_VLinearSum(a, T[2], b, T[1], T[2]);  // z aliasing x, as in CVODE's predictor
    N_VLinearSum(a, O[2], b, O[1], O[2]);
    expect_same(T[2], O[2], "linear sum into x");
  }
  N_VScale(-0.37, T[0], T[2]), N_VScale(-0.37, O[0], O[2]);
  expect_same(T[2], O[2], "scale");
  N_VScale(1.7, T[2], T[2]), N_VScale(1.7, O[2], O[2]);
  expect_same(T[2], O[2], "scale in place");
  N_VAbs(T[2], T[2]), N_VAbs(O[2], O[2]);
  expect_same(T[2], O[2], "abs");
  N_VInv(T[2], T[1]), N_VInv(O[2], O[1]);
  expect_same(T[1], O[1], "inverse");
  N_VAddConst(T[0], 1.25, T[2]), N_VAddConst(O[0], 1.25, O[2]);
  expect_same(T[2], O[2], "add constant");
  N_VProd(T[0], T[1], T[2]), N_VProd(O[0], O[1], O[2]);
  expect_same(T[2], O[2], "product");
  N_VDiv(T[0], T[1], T[2]), N_VDiv(O[0], O[1], O[2]);
  expect_same(T[2], O[2], "divide");
  N_VConst(0.125, T[2]), N_VConst(0.125, O[2]);
  expect_same(T[2], O[2], "constant");
}

TEST(VectorOps, ReductionsAreBitIdentical) {
  Vectors v(2);
  auto& T = v.theirs;
  auto& O = v.ours;
  N_VAbs(T[1], T[1]), N_VAbs(O[1], O[1]);  // weights
  EXPECT_TRUE(same_bits(N_VMaxNorm(T[0]), N_VMaxNorm(O[0])));
  EXPECT_TRUE(same_bits(N_VMin(T[0]), N_VMin(O[0])));
  EXPECT_TRUE(same_bits(N_VMinLocal(T[0]), N_VMinLocal(O[0])));
}

// The weighted sum of squares (and with it the WRMS norm, CVODE's error norm) is summed in
// four interleaved partial sums, not SUNDIALS' sequential order: the same sum to rounding, a
// few ulp for 25 positive terms; and exactly the sum in that order, which the test spells out.
TEST(VectorOps, WeightedNormsSumInFourPartialSums) {
  Vectors v(2);
  auto& T = v.theirs;
  auto& O = v.ours;
  N_VAbs(T[1], T[1]), N_VAbs(O[1], O[1]);  // weights
  const double theirs = N_VWSqrSumLocal(T[0], T[1]), ours = N_VWSqrSumLocal(O[0], O[1]);
  EXPECT_NEAR(ours, theirs, 8 * std::numeric_limits<double>::epsilon() * theirs);
  EXPECT_NEAR(N_VWrmsNorm(O[0], O[1]), N_VWrmsNorm(T[0], T[1]),
              8 * std::numeric_limits<double>::epsilon() * N_VWrmsNorm(T[0], T[1]));
  double partial[4] = {0, 0, 0, 0};
  long i = 0;
  for (; i + 4 <= kLength; i += 4)
    for (int k = 0; k < 4; ++k) {
      const double p = NV_Ith_S(O[0], i + k) * NV_Ith_S(O[1], i + k);
      partial[k] += p * p;
    }
  double expected = (partial[0] + partial[1]) + (partial[2] + partial[3]);
  for (; i < kLength; ++i) {
    const double p = NV_Ith_S(O[0], i) * NV_Ith_S(O[1], i);
    expected += p * p;
  }
  EXPECT_TRUE(same_bits(ours, expected)) << ours << " vs " << expected;
  EXPECT_TRUE(same_bits(N_VWrmsNorm(O[0], O[1]), std::sqrt(expected / static_cast<double>(kLength))));
}

TEST(VectorOps, FusedAndArrayOperationsAreBitIdentical) {
  Vectors v(8);
  auto& T = v.theirs;
  auto& O = v.ours;
  std::vector<double> c{0.5, -1.0, 2.0, 1.0 / 3.0, -0.25};
  N_VLinearCombination(5, c.data(), T.data(), T[5]);
  N_VLinearCombination(5, c.data(), O.data(), O[5]);
  expect_same(T[5], O[5], "linear combination");
  N_VLinearCombination(3, c.data(), T.data() + 5, T[5]);  // z aliasing X[0]
  N_VLinearCombination(3, c.data(), O.data() + 5, O[5]);
  expect_same(T[5], O[5], "linear combination into X[0]");
  N_VScaleAddMulti(3, c.data(), T[0], T.data() + 1, T.data() + 5);
  N_VScaleAddMulti(3, c.data(), O[0], O.data() + 1, O.data() + 5);
  for (int i = 5; i < 8; ++i) expect_same(T[i], O[i], "scale add multi");
  N_VScaleAddMulti(3, c.data(), T[0], T.data() + 5, T.data() + 5);  // Z aliasing Y
  N_VScaleAddMulti(3, c.data(), O[0], O.data() + 5, O.data() + 5);
  for (int i = 5; i < 8; ++i) expect_same(T[i], O[i], "scale add multi in place");
  N_VScaleVectorArray(3, c.data(), T.data(), T.data() + 5);
  N_VScaleVectorArray(3, c.data(), O.data(), O.data() + 5);
  for (int i = 5; i < 8; ++i) expect_same(T[i], O[i], "scale vector array");
}

// error_weights against CVODE's own weights for the same rtol and atol vector: two CVODE
// integrations of y' = -k y, one with CVodeSVtolerances, one with error_weights as its
// CVodeWFtolerances function, must give the same weights and the same solution bit for bit
// after every step.
struct WeightedRun {
  static constexpr double kRtol = 1e-9;
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, atol = nullptr, weights = nullptr;
  SUNNonlinearSolver nls = nullptr;
  void* mem = nullptr;

  static int decay(double, N_Vector y, N_Vector ydot, void*) {
    for (long i = 0; i < kLength; ++i) NV_Ith_S(ydot, i) = -(1.0 + 0.1 * static_cast<double>(i)) * NV_Ith_S(y, i);
    return 0;
  }
  static int ours(N_Vector y, N_Vector w, void* user) {
    error_weights(kRtol, static_cast<WeightedRun*>(user)->atol, y, w);
    return 0;
  }

  explicit WeightedRun(bool use_ours) {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw std::runtime_error("SUNContext_Create failed");
    y = N_VNew_Serial(kLength, ctx);
    atol = N_VNew_Serial(kLength, ctx);
    weights = N_VNew_Serial(kLength, ctx);
    use_fast_vector_ops(y);
    for (long i = 0; i < kLength; ++i) {
      NV_Ith_S(y, i) = std::pow(-1.7, static_cast<double>(i % 5)) * (i % 3 == 0 ? 1e-7 : 1.0);
      NV_Ith_S(atol, i) = i % 2 == 0 ? 3e-11 : 1e-8;
    }
    mem = CVodeCreate(CV_ADAMS, ctx);
    EXPECT_EQ(CVodeInit(mem, decay, 0.0, y), CV_SUCCESS);
    EXPECT_EQ(CVodeSetUserData(mem, this), CV_SUCCESS);
    nls = SUNNonlinSol_FixedPoint(y, 0, ctx);
    EXPECT_EQ(CVodeSetNonlinearSolver(mem, nls), CV_SUCCESS);
    if (use_ours) EXPECT_EQ(CVodeWFtolerances(mem, ours), CV_SUCCESS);
    else EXPECT_EQ(CVodeSVtolerances(mem, kRtol, atol), CV_SUCCESS);
  }
  ~WeightedRun() {
    CVodeFree(&mem);
    SUNNonlinSolFree(nls);
    N_VDestroy(y);
    N_VDestroy(atol);
    N_VDestroy(weights);
    SUNContext_Free(&ctx);
  }
  void step() {
    double t = 0;
    ASSERT_GE(CVode(mem, 1.0, y, &t, CV_ONE_STEP), 0);
    ASSERT_EQ(CVodeGetErrWeights(mem, weights), CV_SUCCESS);
  }
};

TEST(VectorOps, ErrorWeightsAreCvodesOwn) {
  WeightedRun theirs(false), ours(true);
  for (int step = 0; step < 20; ++step) {
    theirs.step();
    ours.step();
    expect_same(theirs.weights, ours.weights, "error weights");
    expect_same(theirs.y, ours.y, "solution");
  }
}

}  // namespace
}  // namespace jumpsim

// CVODE's vector arithmetic on our short state (2n + 1 = 25 entries for the prototype),
// compiled with the project's optimisation. Debian 12's SUNDIALS is built without it: its
// serial N_Vector loops take ~20 instructions an entry, and they were a third of a jump.
#pragma once

#include <sundials/sundials_nvector.h>

namespace jumpsim {

// Replaces the element-wise operations of serial vector v (and of every vector CVODE
// clones from it afterwards) by implementations giving bit-identical results: each entry
// is computed by the same floating-point expression as in SUNDIALS' serial vector and its
// generic fallbacks, and the reductions sum in the same order, but for the weighted sum of
// squares behind the WRMS norm, which sums in four interleaved partial sums (latency: it is
// CVODE's error norm, several per step), the same to rounding.
void use_fast_vector_ops(N_Vector v);

// CVODE's error weights w_i = 1 / (rtol |y_i| + atol_i) in one pass. CVODE's own
// (cvEwtSetSV) takes three vector operations (|y|, rtol |y| + 1 atol, the inverse) for the
// same arithmetic, so the weights are the same bit for bit. Like CVODE with an atol that has
// no zero entry, it checks nothing: with rtol >= 0 and atol > 0 every weight is positive.
void error_weights(double rtol, N_Vector atol, N_Vector y, N_Vector w);

}  // namespace jumpsim

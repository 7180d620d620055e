#include "core/simulate.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

TEST(Smoke, PrototypeRuns) {
  const jumpsim::Model m = jumpsim::test::model_from(jumpsim::test::prototype_document());
  const jumpsim::Result r = jumpsim::simulate(m);
  EXPECT_FALSE(r.events.empty());
}

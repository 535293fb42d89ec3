// Reliability weights W^D (depth-accuracy polynomial) and W^B (boundary
// sigmoid) of seed 002, section 5.1.
#include <gtest/gtest.h>

#include <cmath>

#include "host/semantics/reliability.h"

namespace semfuse::host {
namespace {

TEST(DepthAccuracyCurve, PaperLikeShapeAndExactFit) {
  const DepthAccuracyCurve c = DepthAccuracyCurve::paper_like();
  EXPECT_LT(c.at(0.3), c.at(1.0));
  EXPECT_GT(c.at(2.0), 0.8);
  EXPECT_LT(c.at(4.5), c.at(2.0));
  EXPECT_GE(c.at(-1.0), 0.0);
  EXPECT_LE(c.at(100.0), 1.0);
  EXPECT_DOUBLE_EQ(c.at(100.0), c.at(c.depth_hi));  // holds its end value

  // A polynomial sampled without noise is recovered.
  std::vector<double> d, a, w;
  for (int i = 0; i < 20; ++i) {
    const double x = 0.3 + 0.2 * i;
    d.push_back(x);
    a.push_back(0.1 + 0.4 * x - 0.1 * x * x + 0.004 * x * x * x * x);
    w.push_back(1.0 + i);
  }
  const DepthAccuracyCurve f = DepthAccuracyCurve::fit(d, a, w);
  EXPECT_NEAR(f.coefficients[0], 0.1, 1e-8);
  EXPECT_NEAR(f.coefficients[1], 0.4, 1e-8);
  EXPECT_NEAR(f.coefficients[2], -0.1, 1e-8);
  EXPECT_NEAR(f.coefficients[3], 0.0, 1e-8);
  EXPECT_NEAR(f.coefficients[4], 0.004, 1e-8);
  EXPECT_THROW(DepthAccuracyCurve::fit({1, 2}, {0.5, 0.5}, {1, 1}), std::invalid_argument);

  const DepthAccuracyCurve p = DepthAccuracyCurve::parse(f.to_string());
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(p.coefficients[k], f.coefficients[k], 1e-8);
  EXPECT_THROW(DepthAccuracyCurve::parse("1,2,3"), std::invalid_argument);
  EXPECT_THROW(DepthAccuracyCurve::parse("1,2,x,4,5"), std::invalid_argument);
}

// A fit holds its end values outside the depths it was fitted on; the text
// form keeps that range, so `--depth-weight` given what fit-depth-weight
// prints weighs as the fit does (without it a quartic runs off past 4 m).
TEST(DepthAccuracyCurve, TextKeepsTheFittedRange) {
  const DepthAccuracyCurve f = DepthAccuracyCurve::paper_like();
  const std::string text = f.to_string();
  EXPECT_NE(text.find('@'), std::string::npos) << text;
  const DepthAccuracyCurve p = DepthAccuracyCurve::parse(text);
  EXPECT_NEAR(p.depth_lo, f.depth_lo, 1e-8);
  EXPECT_NEAR(p.depth_hi, f.depth_hi, 1e-8);
  for (double d : {0.05, 0.3, 2.0, 4.5, 7.0}) EXPECT_NEAR(p.at(d), f.at(d), 1e-7) << d;

  const DepthAccuracyCurve bare = DepthAccuracyCurve::parse("0.5,0,0,0,0");
  EXPECT_EQ(bare.depth_lo, 0.0);
  EXPECT_EQ(bare.depth_hi, 10.0);
  EXPECT_EQ(bare.to_string(), "0.5,0,0,0,0");
  const DepthAccuracyCurve ranged = DepthAccuracyCurve::parse("0.5,0.1,0,0,0@0.5:4");
  EXPECT_DOUBLE_EQ(ranged.at(0.1), 0.55);
  EXPECT_DOUBLE_EQ(ranged.at(6.0), 0.9);
  for (const char* bad : {"1,2,3,4,5@", "1,2,3,4,5@1", "1,2,3,4,5@3:2", "1,2,3,4,5@-1:2", "1,2,3,4,5@0:x",
                          "1,2,3,4,nan", "1,2,3,4,5@0:1e300"}) {
    EXPECT_THROW(DepthAccuracyCurve::parse(bad), std::invalid_argument) << bad;
  }
}

TEST(ReliabilityWeights, BoundarySigmoidAtADepthStep) {
  // Left half 1.0 m, right half 2.0 m, a hole in the far corner.
  const uint32_t w = 40, h = 10;
  std::vector<uint16_t> depth(w * h);
  for (uint32_t v = 0; v < h; ++v) {
    for (uint32_t u = 0; u < w; ++u) depth[v * w + u] = u < 20 ? 1000 : 2000;
  }
  depth[0] = 0;
  const ReliabilityWeights r =
      compute_reliability(depth.data(), w, h, 0.001f, DepthAccuracyCurve::paper_like(), {}, false);
  const auto at = [&](const std::vector<float>& m, uint32_t u) { return m[5 * w + u]; };
  const double near_side = 1.0 / (1.0 + std::exp(-8.0 * (0.0 - 0.5)));
  const double far_side = 1.0 / (1.0 + std::exp(-8.0 * (1.0 - 0.5)));
  EXPECT_NEAR(at(r.boundary_weight, 19), near_side, 1e-6);  // within 3 px of the step
  EXPECT_NEAR(at(r.boundary_weight, 17), near_side, 1e-6);
  EXPECT_NEAR(at(r.boundary_weight, 22), far_side, 1e-6);
  EXPECT_EQ(at(r.boundary_weight, 16), 1.0f);  // 4 px away: no boundary in the window
  EXPECT_EQ(at(r.boundary_weight, 30), 1.0f);
  EXPECT_NEAR(at(r.depth_weight, 5), DepthAccuracyCurve::paper_like().at(1.0), 1e-6);
  EXPECT_EQ(r.depth_weight[0], 0.0f);  // no depth, no weight

  const ReliabilityWeights naive = compute_reliability(depth.data(), w, h, 0.001f, {}, {}, true);
  for (float x : naive.depth_weight) ASSERT_EQ(x, 1.0f);
  for (float x : naive.boundary_weight) ASSERT_EQ(x, 1.0f);
}

}  // namespace
}  // namespace semfuse::host

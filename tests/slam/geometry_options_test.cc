// Options of solve/ and optimize/: defaults pass Check(), bad values and unknown keys are
// ConfigErrors, YAML round trip.

#include <gtest/gtest.h>

#include "evp/common/options.h"
#include "evp/slam/loop/loop_closer.h"
#include "evp/slam/optimize/bundle_adjustment.h"
#include "evp/slam/system/slam_options.h"
#include "evp/slam/optimize/pose_optimizer.h"
#include "evp/slam/solve/pnp.h"
#include "evp/slam/solve/triangulation.h"
#include "evp/slam/solve/two_view_reconstruction.h"

namespace evp::slam {
namespace {

TEST(GeometryOptions, DefaultsAreValid) {
  EXPECT_NO_THROW(TwoViewOptions{}.Check());
  EXPECT_NO_THROW(TriangulationOptions{}.Check());
  EXPECT_NO_THROW(PnpOptions{}.Check());
  EXPECT_NO_THROW(PoseOptimizerOptions{}.Check());
  EXPECT_NO_THROW(BundleAdjustmentOptions{}.Check());
}

TEST(GeometryOptions, ReadFromYamlStrictly) {
  TwoViewOptions o;
  ReadOptions(ParseYaml("model_selection: ratio\nransac: {iterations: 50, concurrent: false}\n",
                        "test"),
              "two_view", &o);
  EXPECT_EQ(o.model_selection, "ratio");
  EXPECT_EQ(o.ransac.iterations, 50);
  EXPECT_FALSE(o.ransac.concurrent);
  TwoViewOptions back;
  ReadOptions(ParseYaml(OptionsToYaml(o), "roundtrip"), "two_view", &back);
  EXPECT_EQ(back.model_selection, "ratio");
  EXPECT_EQ(back.ransac.iterations, 50);
  EXPECT_THROW(ReadOptions(ParseYaml("model_selection: magic\n", "t"), "two_view", &o),
               ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("no_such_key: 1\n", "t"), "two_view", &o), ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("ransac: {iterations: 0}\n", "t"), "two_view", &o),
               ConfigError);
  BundleAdjustmentOptions ba;
  EXPECT_THROW(ReadOptions(ParseYaml("max_time_s: -1\n", "t"), "ba", &ba), ConfigError);
  PoseOptimizerOptions po;
  EXPECT_THROW(ReadOptions(ParseYaml("rounds: 0\n", "t"), "pose", &po), ConfigError);
  PnpOptions pnp;
  EXPECT_THROW(ReadOptions(ParseYaml("confidence: 1.5\n", "t"), "pnp", &pnp), ConfigError);
  TriangulationOptions tri;
  EXPECT_THROW(ReadOptions(ParseYaml("max_cos_parallax: 0\n", "t"), "tri", &tri), ConfigError);
}

TEST(GeometryOptions, LoopBoundAndDriftCorrectionRefuseBadValues) {
  LoopOptions loop;
  ReadOptions(ParseYaml("max_correction_m: 0.5\nmax_correction_path_fraction: 0.02\n", "t"),
              "loop", &loop);
  EXPECT_DOUBLE_EQ(loop.max_correction_m, 0.5);
  EXPECT_THROW(ReadOptions(ParseYaml("max_correction_m: -0.1\n", "t"), "loop", &loop), ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("max_correction_path_fraction: -1\n", "t"), "loop", &loop),
               ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("fuse_min_view_cos: 2\n", "t"), "loop", &loop), ConfigError);
  WorldOptions world;
  EXPECT_THROW(ReadOptions(ParseYaml("drift_gain: 0\n", "t"), "world", &world), ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("drift_gain: 1.5\n", "t"), "world", &world), ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("drift_min_error: -0.01\n", "t"), "world", &world),
               ConfigError);
}

}  // namespace
}  // namespace evp::slam

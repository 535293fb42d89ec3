// Test entry point. GPU tests derive from semfuse::test::GpuTest, whose
// TearDown fails the test when the validation layer reported anything.
#include <gtest/gtest.h>

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

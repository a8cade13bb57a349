// SPDX-License-Identifier: Apache-2.0
// Must fail: a plain failing assertion.
#include <gtest/gtest.h>

TEST(Canary, FailingAssertion) { EXPECT_EQ(2 + 2, 5) << "deliberate failure (toolchain/canary)"; }

// SPDX-License-Identifier: Apache-2.0
// Must pass: shows the canary harness itself works.
#include <gtest/gtest.h>

TEST(Canary, Control) { EXPECT_EQ(2 + 2, 4); }

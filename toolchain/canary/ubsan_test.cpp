// SPDX-License-Identifier: Apache-2.0
// Must fail under UndefinedBehaviorSanitizer: signed integer overflow.
#include <climits>

#include <gtest/gtest.h>

namespace {
volatile int gBig = INT_MAX;
}

TEST(Canary, SignedOverflow)
{
	int a = gBig;
	EXPECT_NE(a + 1, 0);
}

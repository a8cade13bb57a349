// SPDX-License-Identifier: Apache-2.0
// Must fail under AddressSanitizer: heap-use-after-free. The pointer escapes
// through a volatile global so the compiler neither warns (-Wuse-after-free is
// an error here) nor optimises the read away.
#include <gtest/gtest.h>

namespace {
int *volatile gEscaped = nullptr;
}

TEST(Canary, HeapUseAfterFree)
{
	gEscaped = new int[4]{ 1, 2, 3, 4 };
	delete[] gEscaped;
	int *p = gEscaped;
	EXPECT_EQ(p[1], 2);
}

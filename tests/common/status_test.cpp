// SPDX-License-Identifier: Apache-2.0
#include "pirouette/common/status.h"

#include <gtest/gtest.h>

using pirouette::Result;
using pirouette::Status;

TEST(Status, OkAndErrorCarryCodeAndMessage)
{
	EXPECT_TRUE(Status::ok().isOk());
	Status s = Status::error(ENODEV, "camera gone");
	EXPECT_FALSE(s.isOk());
	EXPECT_EQ(s.code(), -ENODEV);
	EXPECT_STREQ(s.message(), "camera gone");
	EXPECT_EQ(Status::error(-EIO, "x").code(), -EIO);
}

TEST(Result, HoldsValueOrStatus)
{
	Result<int> good(42);
	ASSERT_TRUE(good.isOk());
	EXPECT_EQ(*good, 42);
	Result<int> bad(Status::error(EINVAL, "bad"));
	EXPECT_FALSE(bad.isOk());
	EXPECT_EQ(bad.status().code(), -EINVAL);
}
